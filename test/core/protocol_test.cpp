// Vibration protocols: ramps (a linear chirp of f with a smoothstep of A) and steps.
//  - FloorMotion's derivatives and its curvature and jerk bounds against finite differences of
//    an independent formula, over random ramps;
//  - the floor root finder under a ramp against a certified brute force (its own bound);
//  - through the engine: a step applies at a mean crossing (position continuous), a ramp's
//    start and end keep position and velocity continuous, a chirp passes the mean frequency
//    at its middle, bad steps are refused with nothing changed, stop freezes a ramp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/floor_root_finder.hpp"

namespace vibrobed {
namespace {

using test::Rng;

/// The ramp, written independently of FloorMotion: u(t) = -A(t) cos(phi(t)).
struct Ramp {
  double t0, phi0, w0, w1, a0, a1, T;
  double s(double t) const { return std::clamp((t - t0) / T, 0.0, 1.0); }
  double amplitude(double t) const {
    const double x = s(t);
    return a0 + (a1 - a0) * (3 * x * x - 2 * x * x * x);
  }
  double phase(double t) const {
    const double tau = t - t0;
    return phi0 + w0 * tau + 0.5 * (w1 - w0) / T * tau * tau;
  }
  double u(double t) const { return -amplitude(t) * std::cos(phase(t)); }
  FloorMotion motion() const {
    FloorMotion m;
    m.t0_s = t0;
    m.phase0_rad = phi0;
    m.omega_radps = w0;
    m.amplitude_m = a0;
    m.ramp_s = T;
    m.alpha_radps2 = (w1 - w0) / T;
    m.delta_amplitude_m = a1 - a0;
    return m;
  }
};

Ramp random_ramp(Rng& rng) {
  Ramp r;
  r.t0 = rng.uniform(0.0, 1.0);
  r.phi0 = rng.uniform(0.0, 2 * kPi);
  r.w0 = 2 * kPi * rng.log_uniform(1.0, 200.0);
  r.w1 = 2 * kPi * rng.log_uniform(1.0, 200.0);
  r.a0 = rng.uniform(0.0, 1.0) < 0.1 ? 0.0 : rng.log_uniform(1e-5, 0.01);
  r.a1 = rng.uniform(0.0, 1.0) < 0.1 ? 0.0 : rng.log_uniform(1e-5, 0.01);
  r.T = rng.log_uniform(0.01, 5.0);
  return r;
}

TEST(FloorMotionRamp, DerivativesAndBoundsAgainstFiniteDifferences) {
  Rng rng(2026);
  double worst_accel_ratio = 0.0, worst_jerk_ratio = 0.0;
  for (int k = 0; k < 300; ++k) {
    const Ramp r = random_ramp(rng);
    const FloorMotion m = r.motion();
    const double h = std::min(1e-5 * r.T, 1e-4 / std::max(r.w0, r.w1));
    for (int j = 0; j <= 400; ++j) {
      const double t = r.t0 + h + (r.T - 2 * h) * j / 400.0;
      ASSERT_NEAR(m.y(t), r.u(t), 1e-12 + 1e-9 * std::abs(r.u(t)));
      const double v_fd = (r.u(t + h) - r.u(t - h)) / (2 * h);
      const double a_fd = (r.u(t + h) - 2 * r.u(t) + r.u(t - h)) / (h * h);
      const double scale_v = std::max(r.a0, r.a1) * std::max(r.w0, r.w1) + 1e-12;
      EXPECT_NEAR(m.vy(t), v_fd, 1e-5 * scale_v) << "ramp " << k << " t " << t;
      EXPECT_NEAR(m.ay(t), a_fd, 1e-3 * m.max_accel() + 1e-9) << "ramp " << k << " t " << t;
      const double j_fd = (m.ay(t + h) - m.ay(t - h)) / (2 * h);
      ASSERT_LE(std::abs(m.ay(t)), m.max_accel() * (1 + 1e-12)) << "ramp " << k << " t " << t;
      ASSERT_LE(std::abs(j_fd), m.max_jerk() * (1 + 1e-6) + 1e-6) << "ramp " << k << " t " << t;
      if (m.max_accel() > 0)
        worst_accel_ratio = std::max(worst_accel_ratio, std::abs(m.ay(t)) / m.max_accel());
      if (m.max_jerk() > 0)
        worst_jerk_ratio = std::max(worst_jerk_ratio, std::abs(j_fd) / m.max_jerk());
    }
    // The ends: the ramp's position and velocity meet the steady motions before and after.
    FloorMotion before;
    before.t0_s = r.t0;
    before.phase0_rad = r.phi0;
    before.omega_radps = r.w0;
    before.amplitude_m = r.a0;
    EXPECT_NEAR(m.y(r.t0), before.y(r.t0), 1e-15);
    EXPECT_NEAR(m.vy(r.t0), before.vy(r.t0), 1e-12 * (1 + std::abs(before.vy(r.t0))));
    const double te = r.t0 + r.T;
    FloorMotion after;
    after.t0_s = te;
    after.phase0_rad = m.phase(te);
    after.omega_radps = r.w1;
    after.amplitude_m = r.a1;
    EXPECT_NEAR(m.y(te), after.y(te), 1e-14);
    EXPECT_NEAR(m.vy(te), after.vy(te), 1e-9 * (1 + std::abs(after.vy(te))));
  }
  std::printf("ramp bounds: worst |u''| / max_accel %.3f, worst |u'''| / max_jerk %.3f\n",
              worst_accel_ratio, worst_jerk_ratio);
}

// The root finder under a ramp: the same certified brute force as floor_root_finder_test.cpp,
// with its own curvature bound: twice the largest |u''| sampled on a fine grid, plus g.
TEST(EarliestFloorContact, MatchesBruteForceUnderARamp) {
  Rng rng(99);
  constexpr double kDeep = 1e-11;
  int failures = 0, found = 0, truth = 0;
  for (int k = 0; k < 20000 && failures < 10; ++k) {
    const Ramp r = random_ramp(rng);
    const FloorMotion m = r.motion();
    FloorQuery q{};
    q.t_now_s = r.t0 + rng.uniform(0.0, 0.9) * r.T;
    q.radius_m = rng.log_uniform(5e-4, 1e-2);
    q.gravity_mps2 = 9.8;
    q.t_max_s = std::min(r.t0 + r.T, q.t_now_s + rng.log_uniform(1e-4, 0.2));
    q.tolerance_m = 1e-12;
    const double on_floor = q.radius_m + r.u(q.t_now_s);
    if (rng.uniform(0, 1) < 0.5) {
      q.y_m = on_floor + rng.log_uniform(1e-12, 0.05);
      q.vy_mps = rng.uniform(-3.0, 3.0);
    } else {
      q.y_m = on_floor + rng.log_uniform(1e-12, 1e-4);
      q.vy_mps = m.vy(q.t_now_s) + rng.uniform(-1.0, 1.0) * rng.log_uniform(1e-9, 0.3);
    }
    auto gap = [&](double t) {
      const double s = t - q.t_now_s;
      return q.y_m + q.vy_mps * s - 0.5 * q.gravity_mps2 * s * s - q.radius_m - r.u(t);
    };
    double sampled = 0.0;
    const double hs = (q.t_max_s - q.t_now_s) / 2000.0;
    for (int j = 1; j < 2000 && hs > 0; ++j) {
      const double t = q.t_now_s + j * hs;
      sampled = std::max(sampled, std::abs((r.u(t + hs) - 2 * r.u(t) + r.u(t - hs)) / (hs * hs)));
    }
    const double M = q.gravity_mps2 + 2.0 * sampled + 1e-6;
    // Certified first penetration below -kDeep.
    std::function<double(double, double, double, double, int)> refine =
        [&](double ta, double tb, double ha, double hb, int depth) -> double {
      const double w = tb - ta;
      if (std::min(ha, hb) - M * w * w / 8.0 > -kDeep) return kInf;
      if (w < 1e-13 || depth > 80) return hb <= -kDeep ? tb : kInf;
      const double tm = 0.5 * (ta + tb), hm = gap(tm);
      const double left = refine(ta, tm, ha, hm, depth + 1);
      if (std::isfinite(left)) return left;
      if (hm <= -kDeep) return tm;
      return refine(tm, tb, hm, hb, depth + 1);
    };
    double t_true = kInf;
    double ta = q.t_now_s, ha = gap(ta);
    for (int j = 1; j <= 400 && !std::isfinite(t_true); ++j) {
      const double tb = q.t_now_s + (q.t_max_s - q.t_now_s) * j / 400.0;
      const double hb = gap(tb);
      t_true = refine(ta, tb, ha, hb, 0);
      ta = tb;
      ha = hb;
    }
    truth += std::isfinite(t_true);
    const FloorContact fc = earliest_floor_contact(q, m);
    if (fc.found) {
      ++found;
      if (!(gap(fc.time_s) <= q.tolerance_m + 1e-13) || !(fc.time_s <= t_true)) {
        ++failures;
        ADD_FAILURE() << "ramp case " << k << ": found at " << fc.time_s << " (gap "
                      << gap(fc.time_s) << "), brute force " << t_true;
      }
    } else if (std::isfinite(t_true) && fc.iterations < q.max_iterations) {
      ++failures;
      ADD_FAILURE() << "ramp case " << k << ": missed the contact at " << t_true;
    }
  }
  std::printf("ramp root finder: 20000 states, %d contacts found (brute force %d)\n", found, truth);
  EXPECT_EQ(failures, 0);
  EXPECT_GT(found, 2000);
}

Scene quiet_bed() {
  Scene s;
  s.intruders.clear();
  s.num_granules = 60;
  s.duration_s = 3.0;
  return s;
}

/// Steps the engine to t_end; at every applied change checks the floor's continuity
/// (position always; velocity at a ramp's start and end) and returns the changes seen.
struct Change {
  double t, y_jump, v_jump;
  VibrationState after;
};
std::vector<Change> run_and_watch(Engine& e, double t_end) {
  std::vector<Change> out;
  std::uint64_t changes = e.vibration().changes;
  FloorMotion before = e.floor();
  while (e.step(t_end)) {
    const VibrationState v = e.vibration();
    if (v.changes != changes) {
      const double t = e.time();
      out.push_back({t, e.floor().y(t) - before.y(t), e.floor().vy(t) - before.vy(t), v});
      changes = v.changes;
    }
    before = e.floor();
  }
  return out;
}

TEST(EngineProtocol, StepsAtMeanCrossingsRampsContinuousChirpThroughTheMean) {
  Scene s = quiet_bed();
  ProtocolStep ramp;
  ramp.at_s = 0.5;
  ramp.frequency_hz = 20.0;
  ramp.gamma = 2.0;
  ramp.ramp_s = 0.5;
  ProtocolStep step;
  step.at_s = 1.5;
  step.gamma = 4.0;
  s.protocol = {ramp, step};
  Engine e(s);
  const double a_start = e.floor().amplitude_m;
  // The chirp's middle: f is the mean (linear in t), A the mean (smoothstep(1/2) = 1/2).
  e.advance_to(0.75);
  const VibrationState mid = e.vibration();
  EXPECT_TRUE(mid.ramping);
  EXPECT_EQ(mid.protocol_step, 0);
  EXPECT_NEAR(mid.frequency_hz, 15.0, 1e-9);
  const double a_end = 2.0 * 9.8 / std::pow(2 * kPi * 20.0, 2);
  EXPECT_NEAR(mid.amplitude_m, 0.5 * (a_start + a_end), 1e-12);
  const std::vector<Change> changes = run_and_watch(e, 2.0);
  // Seen here: the ramp's end (1.0 s), the step (at 1.5 s: the protocol step, then its
  // application at the next mean crossing).
  ASSERT_GE(changes.size(), 3u);
  double t_end_seen = -1, t_step_applied = -1;
  for (const Change& c : changes) {
    EXPECT_NEAR(c.y_jump, 0.0, 1e-15) << "the floor position jumped at t = " << c.t;
    if (std::abs(c.t - 1.0) < 1e-12) {
      t_end_seen = c.t;
      EXPECT_NEAR(c.v_jump, 0.0, 1e-9) << "the floor velocity jumped at the ramp's end";
      EXPECT_FALSE(c.after.ramping);
      EXPECT_NEAR(c.after.frequency_hz, 20.0, 1e-12);
      EXPECT_NEAR(c.after.gamma, 2.0, 1e-12);
    }
    if (c.t >= 1.5 && std::abs(c.after.gamma - 4.0) < 1e-9) t_step_applied = c.t;
  }
  EXPECT_EQ(t_end_seen, 1.0);
  ASSERT_GT(t_step_applied, 0.0) << "the step never applied";
  // A step applies at the next mean crossing: within half a period, where y_f = 0.
  EXPECT_LE(t_step_applied - 1.5, 0.5 / 20.0 + 1e-12);
  EXPECT_LT(std::abs(e.floor().y(t_step_applied)), 1e-12);
  EXPECT_TRUE(e.vibration().protocol_done);
  EXPECT_LE(e.check_invariants().max_overlap_m, 1e-12);
}

TEST(EngineProtocol, BadStepsAreRefusedAndNothingChanges) {
  Engine e(quiet_bed());
  e.advance_to(0.1);
  const VibrationState before = e.vibration();
  auto refused = [&](std::vector<ProtocolStep> steps, const std::string& words) {
    try {
      e.start_protocol(steps);
      ADD_FAILURE() << "accepted; expected: " << words;
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find(words), std::string::npos) << ex.what();
    }
    const VibrationState now = e.vibration();
    EXPECT_EQ(now.changes, before.changes);
    EXPECT_EQ(now.protocol_steps, 0u);
  };
  ProtocolStep ok;
  ok.at_s = 0.1;
  ok.frequency_hz = 12.0;
  ProtocolStep bad_f = ok;
  bad_f.frequency_hz = 600.0;
  refused({ok, bad_f}, "protocol step 1.frequency_hz = 600");
  ProtocolStep bad_gamma = ok;
  bad_gamma.at_s = 0.2;
  bad_gamma.frequency_hz.reset();
  bad_gamma.gamma = 25.0;
  refused({ok, bad_gamma}, "protocol step 1.gamma = 25");
  ProtocolStep early = ok;
  early.ramp_s = 1.0;
  ProtocolStep second = ok;
  second.at_s = 0.5;  // before the first ramp ends
  refused({early, second}, "steps must follow each other");
  ProtocolStep both = ok;
  both.gamma = 2.0;
  both.amplitude_m = 1e-3;
  refused({both}, "not both");
  ProtocolStep shake = ok;
  shake.horizontal_amplitude_m = 0.5;
  shake.horizontal_frequency_hz = 100.0;  // 0.5 m (2 pi 100)^2 far beyond 20 g
  refused({shake}, "horizontal acceleration");
}

TEST(EngineProtocol, StopFreezesARampAtTheNextMeanCrossing) {
  Scene s = quiet_bed();
  ProtocolStep ramp;
  ramp.at_s = 0.2;
  ramp.frequency_hz = 30.0;
  ramp.ramp_s = 2.0;
  s.protocol = {ramp};
  Engine e(s);
  e.advance_to(0.7);
  ASSERT_TRUE(e.vibration().ramping);
  const double f_stop = e.vibration().frequency_hz;
  e.stop_protocol();
  const std::vector<Change> changes = run_and_watch(e, 1.0);
  ASSERT_EQ(changes.size(), 1u);
  const Change& c = changes.front();
  EXPECT_LE(c.t - 0.7, 0.5 / f_stop + 1e-9);
  EXPECT_NEAR(c.y_jump, 0.0, 1e-15);
  EXPECT_NEAR(c.v_jump, 0.0, 1e-9);
  EXPECT_FALSE(c.after.ramping);
  EXPECT_GT(c.after.frequency_hz, 10.0);
  EXPECT_LT(c.after.frequency_hz, 30.0);
  EXPECT_TRUE(e.vibration().protocol_done);
}

}  // namespace
}  // namespace vibrobed
