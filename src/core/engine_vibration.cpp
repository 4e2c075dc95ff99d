// Vibration changes and protocols: live steps, ramps (chirps) and horizontal shaking.
//
// Each axis (the floor's height, the container's x) is one FloorMotion segment at a time and a
// short list of changes not yet applied. A step applies at the next instant its axis passes
// the mean position (u = 0), so u never jumps; a ramp starts at once on a steady axis (A' = 0
// at both ends of the smoothstep, so u' never jumps either) and ends with a change at its end
// time. Every change is a global event: the disks re-predict, because the floor root finder's
// curvature bound holds only within one segment (Engine::motion_valid_until caps searches).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/limits.hpp"

namespace vibrobed {

namespace {

/// The next instant after `now` at which the axis passes its mean position (cos phi = 0);
/// `now` when it does not move. Under a chirp phi is quadratic in t, so this is a root.
double next_mean_crossing(const FloorMotion& m, double now) {
  const double w = m.omega(now);
  if (m.max_amplitude() == 0.0 || !(w > 0.0)) return now;
  const double phi = m.phase(now);
  const double k = std::floor((phi - 0.5 * kPi) / kPi) + 1.0;
  const double dphi = 0.5 * kPi + k * kPi - phi;  // in (0, pi]
  // 0.5 alpha tau^2 + w tau = dphi: the stable form of the smaller positive root.
  const double disc = w * w + 2.0 * m.alpha_radps2 * dphi;
  if (!(disc >= 0.0)) return kInf;
  return now + 2.0 * dphi / (w + std::sqrt(disc));
}

std::string step_name(std::size_t k) {
  return "protocol step " + std::to_string(k);
}

}  // namespace

// --- limits ----------------------------------------------------------------------------

void Engine::check_vibration_limits(double f, double a, const char* who) const {
  char buf[320];
  if (!limits::kFrequencyHz.contains(f)) {
    std::snprintf(buf, sizeof buf, "%s: frequency_hz = %g: must be %s", who, f,
                  limits::kFrequencyHz.text().c_str());
    throw std::invalid_argument(buf);
  }
  const double omega = 2.0 * kPi * f;
  const double gamma = g_ > 0.0 ? a * omega * omega / g_ : 0.0;
  // A tiny margin for the round trip Gamma -> A -> Gamma at the range's ends.
  if (!(a >= 0.0) || !(gamma >= limits::kGamma.lo && gamma <= limits::kGamma.hi * (1.0 + 1e-12))) {
    std::snprintf(buf, sizeof buf, "%s: Gamma = %g (A = %g m at f = %g Hz): must be %s", who, gamma,
                  a, f, limits::kGamma.text().c_str());
    throw std::invalid_argument(buf);
  }
  if (a + 0.5 * scene_.granule_diameter_m >= ceiling_) {
    std::snprintf(buf, sizeof buf,
                  "%s: amplitude A = %g m (Gamma = %g at f = %g Hz) reaches the ceiling: A + d0/2 "
                  "must be < %g m (container.ceiling_d0)",
                  who, a, gamma, f, ceiling_);
    throw std::invalid_argument(buf);
  }
}

void Engine::check_horizontal_limits(double a, double f, const char* who) const {
  char buf[320];
  if (!limits::kHorizontalAmplitudeM.contains(a)) {
    std::snprintf(buf, sizeof buf, "%s: horizontal_amplitude_m = %g: must be %s", who, a,
                  limits::kHorizontalAmplitudeM.text().c_str());
    throw std::invalid_argument(buf);
  }
  if (a == 0.0) return;
  if (!limits::kFrequencyHz.contains(f)) {
    std::snprintf(buf, sizeof buf,
                  "%s: horizontal_frequency_hz = %g: must be %s while horizontal_amplitude_m > 0",
                  who, f, limits::kFrequencyHz.text().c_str());
    throw std::invalid_argument(buf);
  }
  const double w = 2.0 * kPi * f;
  if (!(a * w * w <= limits::kMaxHorizontalAccelMps2)) {
    std::snprintf(buf, sizeof buf,
                  "%s: horizontal acceleration A_x (2 pi f_x)^2 = %g m/s^2 (A_x = %g m, f_x = %g "
                  "Hz): must be <= %g",
                  who, a * w * w, a, f, limits::kMaxHorizontalAccelMps2);
    throw std::invalid_argument(buf);
  }
}

// --- live changes ----------------------------------------------------------------------

VibrationChange Engine::request_vibration(double frequency_hz, double gamma, double amplitude_m) {
  auto bad = [](double x) { return !std::isfinite(x); };
  if (bad(frequency_hz) || bad(gamma) || bad(amplitude_m))
    throw std::invalid_argument(
        "set_vibration: frequency, gamma and amplitude must be finite numbers");
  if (gamma > 0.0 && amplitude_m > 0.0)
    throw std::invalid_argument("set_vibration: give gamma or amplitude_m, not both");
  if (frequency_hz < 0.0)
    throw std::invalid_argument("set_vibration: frequency_hz must be > 0 (or 0 to keep it)");
  if (gamma < 0.0 || amplitude_m < 0.0)
    throw std::invalid_argument(
        "set_vibration: gamma and amplitude_m must be >= 0 (0 keeps the amplitude)");
  const VibrationState now = vibration();
  const double f = frequency_hz > 0.0 ? frequency_hz : now.frequency_hz;
  const double omega = 2.0 * kPi * f;
  double a;
  if (amplitude_m > 0.0) {
    a = amplitude_m;
  } else if (gamma > 0.0) {
    a = gamma * g_ / (omega * omega);
  } else {
    // Keep Gamma when only the frequency changes (Gamma is what the paper holds fixed).
    a = g_ > 0.0 ? now.gamma * g_ / (omega * omega) : now.amplitude_m;
  }
  return schedule_vibration(f, a);
}

VibrationChange Engine::request_vibration_exact(double frequency_hz, double gamma) {
  if (!std::isfinite(frequency_hz) || !std::isfinite(gamma))
    throw std::invalid_argument("set_vibration: frequency and gamma must be finite numbers");
  const double omega = 2.0 * kPi * frequency_hz;
  return schedule_vibration(frequency_hz, g_ > 0.0 ? gamma * g_ / (omega * omega) : 0.0);
}

VibrationChange Engine::schedule_vibration(double f, double a) {
  check_vibration_limits(f, a, "set_vibration");
  AxisChange change;
  change.omega_radps = 2.0 * kPi * f;
  change.amplitude_m = a;
  VibrationChange c;
  c.frequency_hz = f;
  c.amplitude_m = a;
  c.gamma = g_ > 0.0 ? a * change.omega_radps * change.omega_radps / g_ : 0.0;
  c.applies_from_s = schedule_axis(true, change);
  return c;
}

double Engine::request_horizontal(double amplitude_m, double frequency_hz) {
  if (!std::isfinite(amplitude_m) || !std::isfinite(frequency_hz))
    throw std::invalid_argument("set_vibration: horizontal values must be finite numbers");
  const double f = frequency_hz > 0.0 ? frequency_hz : vibration().horizontal_frequency_hz;
  check_horizontal_limits(amplitude_m, f, "set_vibration");
  AxisChange change;
  change.omega_radps = 2.0 * kPi * f;
  change.amplitude_m = amplitude_m;
  return schedule_axis(false, change);
}

std::optional<VibrationChange> Engine::pending_vibration() const {
  if (floor_changes_.empty()) return std::nullopt;
  const AxisChange& a = floor_changes_.back();
  VibrationChange c;
  c.frequency_hz = a.omega_radps / (2.0 * kPi);
  c.amplitude_m = a.amplitude_m;
  c.gamma = g_ > 0.0 ? a.amplitude_m * a.omega_radps * a.omega_radps / g_ : 0.0;
  c.applies_from_s = a.at_s;
  return c;
}

// When the change applies: a ramp on a steady axis at once; a step (or a ramp on an axis
// still ramping) at the next mean crossing: within the running ramp it replaces the ramp's
// end, otherwise it follows it, counted on the steady motion after the ramp.
double Engine::schedule_axis(bool vertical, AxisChange change) {
  FloorMotion& m = vertical ? floor_ : shake_;
  std::vector<AxisChange>& list = vertical ? floor_changes_ : shake_changes_;
  // Only a ramp's end survives a new request; any step queued after it is replaced.
  list.erase(
      std::remove_if(list.begin(), list.end(), [](const AxisChange& c) { return !c.ramp_end; }),
      list.end());
  if (!m.ramping() && change.ramp_s > 0.0) {
    change.at_s = now_;
  } else {
    double t = next_mean_crossing(m, now_);
    if (m.ramping() && !(t < m.ramp_end_s())) {
      FloorMotion after = m;  // the steady motion from the ramp's end
      const double te = m.ramp_end_s();
      after.phase0_rad = m.phase(te);
      after.omega_radps = m.omega(te);
      after.amplitude_m = m.amplitude(te);
      after.t0_s = te;
      after.alpha_radps2 = after.delta_amplitude_m = after.ramp_s = 0.0;
      t = next_mean_crossing(after, te);
    } else if (m.ramping()) {
      list.clear();  // this step ends the ramp where it is
    }
    change.at_s = t;
  }
  list.push_back(change);
  update_motion_until();
  repredict_after(change.at_s);
  return change.at_s;
}

void Engine::apply_axis(bool vertical) {
  wake_bed();  // at the old motion's velocity; the bed rests again once the checks allow
  FloorMotion& m = vertical ? floor_ : shake_;
  std::vector<AxisChange>& list = vertical ? floor_changes_ : shake_changes_;
  const AxisChange c = list.front();
  list.erase(list.begin());
  const double w_now = m.omega(now_), a_now = m.amplitude(now_);
  FloorMotion next;
  // Keep the phase continuous; reduce it to [0, 2 pi) to keep cos/sin accurate. A still axis
  // (amplitude 0: every instant is a mean crossing) starts at its mean, rising: phase pi/2
  // (y = -A cos(phase) = 0). At the old phase the floor or walls jumped to -A cos(phase),
  // into the disks resting on them.
  next.phase0_rad = a_now > 0.0 ? std::fmod(m.phase(now_), 2.0 * kPi) : 0.5 * kPi;
  next.t0_s = now_;
  if (c.freeze) {
    next.omega_radps = w_now;
    next.amplitude_m = a_now;
  } else if (c.ramp_s > 0.0) {
    next.omega_radps = w_now;
    next.amplitude_m = a_now;
    next.ramp_s = c.ramp_s;
    next.alpha_radps2 = (c.omega_radps - w_now) / c.ramp_s;
    next.delta_amplitude_m = c.amplitude_m - a_now;
    AxisChange end;
    end.at_s = now_ + c.ramp_s;
    end.omega_radps = c.omega_radps;
    end.amplitude_m = c.amplitude_m;
    end.ramp_end = true;
    list.clear();
    list.push_back(end);
  } else if (c.ramp_end) {
    // The ramp's own end values, exactly (not the rounded sum of its rates).
    next.omega_radps = c.omega_radps;
    next.amplitude_m = c.amplitude_m;
  } else {
    next.omega_radps = c.omega_radps;
    next.amplitude_m = c.amplitude_m;
  }
  m = next;
  ++vibration_changes_;
  update_motion_until();
  after_motion_change(vertical);
}

void Engine::after_motion_change(bool vertical) {
  if (vertical) {
    floor_cache_t_ = std::numeric_limits<double>::quiet_NaN();
  } else if (!scene_.periodic_x && shake_.max_amplitude() > 0.0) {
    walls_move_ = true;
    if (shake_.max_amplitude() > grid_margin_m_) {  // the walls reach beyond the grid
      grid_margin_m_ = shake_.max_amplitude();
      setup_grid();
    }
  }
  const double w_max =
      std::max(floor_.max_omega(), walls_move_ || !scene_.periodic_x ? shake_.max_omega() : 0.0);
  const double f_max = w_max / (2.0 * kPi);
  horizon_s_ = f_max > 0.0 ? std::min(0.01, 0.25 / f_max) : 0.01;
  update_boundary_rows();
  for (std::uint32_t i = 0; i < disks_.size(); ++i) predict(i);
  schedule_rest_check();
}

// --- protocols -------------------------------------------------------------------------

void Engine::start_protocol(const std::vector<ProtocolStep>& steps) {
  if (steps.size() > limits::kMaxProtocolSteps)
    throw std::invalid_argument("protocol: " + std::to_string(steps.size()) + " steps: at most " +
                                std::to_string(limits::kMaxProtocolSteps));
  // Resolve every step's targets against the previous step's (the first against what the
  // container will do once its queued changes are applied) and check them all first.
  const VibrationState now = vibration();
  double w = 2.0 * kPi * now.frequency_hz, a = now.amplitude_m;
  double wx = 2.0 * kPi * now.horizontal_frequency_hz, ax = now.horizontal_amplitude_m;
  if (!floor_changes_.empty()) {
    w = floor_changes_.back().omega_radps;
    a = floor_changes_.back().amplitude_m;
  }
  if (!shake_changes_.empty()) {
    wx = shake_changes_.back().omega_radps;
    ax = shake_changes_.back().amplitude_m;
  }
  std::vector<ProtocolStep> resolved;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const ProtocolStep& st = steps[k];
    const std::string name = step_name(k);
    try {
      validate_protocol_step(scene_, st, name);
    } catch (const SceneError& e) {
      throw std::invalid_argument(e.what());
    }
    if (k > 0 && st.at_s < steps[k - 1].at_s + steps[k - 1].ramp_s) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "%s: at_s = %g: steps must follow each other: must be >= the previous "
                    "step's at_s + ramp_s = %g",
                    name.c_str(), st.at_s, steps[k - 1].at_s + steps[k - 1].ramp_s);
      throw std::invalid_argument(buf);
    }
    const double gamma_before = g_ > 0.0 ? a * w * w / g_ : 0.0;
    if (st.frequency_hz) w = 2.0 * kPi * *st.frequency_hz;
    if (st.amplitude_m) {
      a = *st.amplitude_m;
    } else if (st.gamma) {
      a = g_ > 0.0 ? *st.gamma * g_ / (w * w) : 0.0;
    } else if (st.frequency_hz && g_ > 0.0) {
      a = gamma_before * g_ / (w * w);  // only f given: keep Gamma, as live changes do
    }
    if (st.horizontal_frequency_hz) wx = 2.0 * kPi * *st.horizontal_frequency_hz;
    if (st.horizontal_amplitude_m) ax = *st.horizontal_amplitude_m;
    check_vibration_limits(w / (2.0 * kPi), a, name.c_str());
    check_horizontal_limits(ax, wx / (2.0 * kPi), name.c_str());
    ProtocolStep r = st;
    r.frequency_hz = w / (2.0 * kPi);
    r.amplitude_m = a;
    r.gamma = g_ > 0.0 ? a * w * w / g_ : 0.0;
    r.horizontal_frequency_hz = wx / (2.0 * kPi);
    r.horizontal_amplitude_m = ax;
    resolved.push_back(r);
  }
  stop_protocol();
  protocol_ = std::move(resolved);
  protocol_next_ = 0;
  protocol_step_ = -1;
  protocol_start_s_ = now_;
  update_motion_until();
  if (!protocol_.empty()) repredict_after(protocol_start_s_ + protocol_.front().at_s);
}

void Engine::stop_protocol() {
  protocol_next_ = protocol_.size();
  update_motion_until();
  for (bool vertical : {true, false}) {
    FloorMotion& m = vertical ? floor_ : shake_;
    if (!m.ramping()) continue;
    AxisChange freeze;
    freeze.freeze = true;
    schedule_axis(vertical, freeze);
  }
}

void Engine::apply_protocol_step() {
  const std::size_t k = protocol_next_++;
  protocol_step_ = static_cast<int>(k);
  update_motion_until();
  const ProtocolStep& st = protocol_[k];
  AxisChange v;
  v.omega_radps = 2.0 * kPi * *st.frequency_hz;
  v.amplitude_m = *st.amplitude_m;
  v.ramp_s = st.ramp_s;
  const VibrationState now = vibration();
  const bool v_same = std::abs(v.omega_radps - 2.0 * kPi * now.frequency_hz) <= 0.0 &&
                      v.amplitude_m == now.amplitude_m && floor_changes_.empty();
  if (!v_same) schedule_axis(true, v);
  AxisChange h;
  h.omega_radps = 2.0 * kPi * *st.horizontal_frequency_hz;
  h.amplitude_m = *st.horizontal_amplitude_m;
  h.ramp_s = st.ramp_s;
  const bool h_same = h.amplitude_m == now.horizontal_amplitude_m &&
                      (h.amplitude_m == 0.0 ||
                       std::abs(h.omega_radps - 2.0 * kPi * now.horizontal_frequency_hz) <= 0.0) &&
                      shake_changes_.empty();
  if (!h_same) schedule_axis(false, h);
  ++vibration_changes_;
  // Nothing scheduled: floor searches were capped at this step; let them look further.
  if (v_same && h_same) repredict_after(now_);
}

VibrationState Engine::vibration() const {
  VibrationState s;
  s.frequency_hz = floor_.frequency_hz(now_);
  s.amplitude_m = floor_.amplitude(now_);
  s.gamma = floor_.gamma(g_, now_);
  s.horizontal_amplitude_m = shake_.amplitude(now_);
  s.horizontal_frequency_hz = shake_.frequency_hz(now_);
  s.ramping = floor_.ramping() || shake_.ramping();
  s.protocol_step = protocol_step_;
  s.protocol_steps = protocol_.size();
  s.protocol_done = protocol_next_ >= protocol_.size() && !s.ramping && floor_changes_.empty() &&
                    shake_changes_.empty();
  s.changes = vibration_changes_;
  return s;
}

// --- global events ---------------------------------------------------------------------

double Engine::next_global_time() const {
  double t = motion_valid_until();  // axis changes and the next protocol step
  return std::min({t, next_intruder_try_s_, next_rest_check_s_});
}

void Engine::process_global_event(double t) {
  now_ = std::max(now_, t);
  // Ties: axis changes first (a ramp's end before the step that follows it), then the
  // protocol, then insertions, then the rest check.
  if (!floor_changes_.empty() && floor_changes_.front().at_s <= now_) {
    apply_axis(true);
  } else if (!shake_changes_.empty() && shake_changes_.front().at_s <= now_) {
    apply_axis(false);
  } else if (protocol_next_ < protocol_.size() &&
             protocol_start_s_ + protocol_[protocol_next_].at_s <= now_) {
    apply_protocol_step();
  } else if (next_rest_check_s_ <= now_ && !(next_intruder_try_s_ <= now_)) {
    rest_check();
  } else {
    wake_bed();
    try_insert_intruders();
  }
}

}  // namespace vibrobed
