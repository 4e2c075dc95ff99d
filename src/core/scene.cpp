// Scene: derived quantities and the validator. Core C++ only (no YAML): the loader in
// src/io/scene_loader.cpp parses and type-checks, this file checks ranges and consistency.
// Every message is one line and starts with the dotted YAML key and the bad value.
#include "vibrobed/core/scene.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "vibrobed/core/limits.hpp"
#include "vibrobed/core/types.hpp"

namespace vibrobed {

double Scene::amplitude_m() const {
  const double omega = 2.0 * kPi * frequency_hz;
  return gamma * gravity_mps2 / (omega * omega);
}

namespace {

// Upper bounds that only guard the engine against absurd allocations (cell grid, disk
// arrays, output buffers); far beyond anything the paper or a real-time run needs.
constexpr double kMaxWidthD0 = 1e5;
constexpr double kMaxCeilingD0 = 1e5;
constexpr double kMaxRateHz = 1e6;
constexpr double kMaxFloorToleranceM = 1e-6;
constexpr std::size_t kMaxNameLength = 256;

/// Shortest text that reads back to the same double ("1e-05", "3.6", "nan", "-inf"); huge
/// or tiny values in %g form (never a 309-digit DBL_MAX).
std::string num(double x) {
  char buf[64];
  if (std::isfinite(x) && x != 0.0 && (std::abs(x) >= 1e16 || std::abs(x) < 1e-16)) {
    std::snprintf(buf, sizeof buf, "%.6g", x);
    return buf;
  }
  const auto result = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, result.ptr);
}

std::string num(long long x) {
  return std::to_string(x);
}

/// Four significant digits, for derived quantities in explanations.
std::string approx(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

/// A string value for a message: quoted, control characters escaped, long ones cut.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (std::size_t i = 0; i < s.size() && i < 64; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (s.size() > 64) out += "...";
  return out + "\"";
}

[[noreturn]] void fail(const std::string& key, const std::string& value,
                       const std::string& problem) {
  throw SceneError(key, key + " = " + value + ": " + problem);
}

/// An interval of allowed values; infinite ends are unbounded.
struct Range {
  double lo = -kInf;
  bool lo_open = false;
  double hi = kInf;
  bool hi_open = false;

  bool contains(double x) const {
    if (!std::isfinite(x)) return false;
    if (lo_open ? !(x > lo) : !(x >= lo)) return false;
    if (hi_open ? !(x < hi) : !(x <= hi)) return false;
    return true;
  }
  std::string text() const {
    const bool has_lo = std::isfinite(lo);
    const bool has_hi = std::isfinite(hi);
    if (has_lo && has_hi) {
      return std::string("in ") + (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) +
             (hi_open ? ")" : "]");
    }
    if (has_lo) return (lo_open ? "> " : ">= ") + num(lo);
    if (has_hi) return (hi_open ? "< " : "<= ") + num(hi);
    return "";
  }
};

Range above(double lo) {
  return {lo, true, kInf, false};
}
Range at_least(double lo) {
  return {lo, false, kInf, false};
}
/// The closed interval of one of the carried limits (vibrobed/core/limits.hpp).
Range carried(const limits::Interval& in) {
  return {in.lo, false, in.hi, false};
}

void check(const std::string& key, double x, const Range& range,
           const std::string& condition = "") {
  if (range.contains(x)) return;
  std::string allowed = "must be a finite number";
  const std::string bounds = range.text();
  if (!bounds.empty()) allowed += " " + bounds;
  if (!condition.empty()) allowed += " " + condition;
  fail(key, num(x), allowed);
}

void check_contact(const Scene& s, const ContactParams& c, const std::string& mu_key,
                   const std::string& beta0_key, const std::string& e0_key) {
  check(mu_key, c.mu, carried(limits::kMu));
  check(beta0_key, c.beta0, carried(limits::kBeta0));
  // Constant model: e = 1 - e0 must itself be a restitution coefficient; Eq. 5: e0 > 1
  // clamps e to 0 for almost every impact, outside what the engine was measured to carry.
  check(e0_key, c.e0, carried(limits::kE0),
        s.restitution == RestitutionModel::Constant ? "with contact.restitution = constant" : "");
}

/// Height of the floor's highest position in d0, with where it comes from.
double floor_top_d0(const Scene& s) {
  return s.amplitude_m() / s.granule_diameter_m;
}

std::string floor_top_text(const Scene& s) {
  return "the floor's highest position A/d0 = " + approx(floor_top_d0(s)) +
         ", A = vibration.gamma * vibration.gravity_mps2 / (2 pi vibration.frequency_hz)^2, "
         "d0 = granule.diameter_m";
}

/// Lattice rows (spacing s, first row centre at A + d0) whose top stays below the ceiling.
bool rows_fit(const Scene& s, double rows) {
  const double top = floor_top_d0(s) + 1.0 + (rows - 1.0) * s.lattice_spacing_d0 + 0.5;
  return top < s.ceiling_d0;
}

long long max_rows(const Scene& s) {
  const double room = s.ceiling_d0 - floor_top_d0(s) - 1.5;
  if (!(room > 0)) return 0;
  // ceil(room / s) rows satisfy (rows - 1) s < room; fix up rounding with the exact test.
  auto rows = static_cast<long long>(std::ceil(room / s.lattice_spacing_d0));
  for (int i = 0; i < 4 && rows > 0 && !rows_fit(s, static_cast<double>(rows)); ++i) --rows;
  for (int i = 0; i < 4 && rows_fit(s, static_cast<double>(rows + 1)); ++i) ++rows;
  return rows;
}

/// True when `s` is valid UTF-8 without control characters.
bool printable_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t extra = 0;
    std::uint32_t code = 0;
    if (c < 0x80) {
      if (c < 0x20 || c == 0x7f) return false;
      ++i;
      continue;
    } else if ((c & 0xe0) == 0xc0) {
      extra = 1;
      code = c & 0x1fu;
    } else if ((c & 0xf0) == 0xe0) {
      extra = 2;
      code = c & 0x0fu;
    } else if ((c & 0xf8) == 0xf0) {
      extra = 3;
      code = c & 0x07u;
    } else {
      return false;
    }
    if (i + extra >= s.size()) return false;  // truncated sequence
    for (std::size_t k = 1; k <= extra; ++k) {
      const auto next = static_cast<unsigned char>(s[i + k]);
      if ((next & 0xc0) != 0x80) return false;
      code = (code << 6) | (next & 0x3fu);
    }
    static constexpr std::uint32_t kMinCode[] = {0, 0x80, 0x800, 0x10000};
    if (code < kMinCode[extra] || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff) ||
        (code >= 0x80 && code < 0xa0)) {
      return false;  // overlong, out of range, surrogate or C1 control
    }
    i += extra + 1;
  }
  return true;
}

void check_name(const std::string& name) {
  if (name.empty() || name.size() > kMaxNameLength || !printable_utf8(name)) {
    fail("name", quoted(name),
         "must be a non-empty UTF-8 string of at most " + std::to_string(kMaxNameLength) +
             " bytes without control characters");
  }
}

}  // namespace

void validate_intruder_keys(const IntruderSpec& in, const std::string& prefix) {
  const std::string p = prefix + ".";
  check(p + "insert_time_s", in.insert_time_s, at_least(0));
  check(p + "diameter_ratio", in.diameter_ratio, carried(limits::kIntruderDiameterRatio));
  check(p + "mass_ratio", in.mass_ratio, carried(limits::kIntruderMassRatio));
  check(p + "height_d0", in.height_d0, above(0));
  if (in.x_d0) check(p + "x_d0", *in.x_d0, Range{});
  if (in.inertia_factor) check(p + "inertia_factor", *in.inertia_factor, Range{0, true, 1, false});
}

void validate_intruder(const Scene& s, const IntruderSpec& in, const std::string& prefix) {
  const std::string p = prefix + ".";
  validate_intruder_keys(in, prefix);

  const double d = in.diameter_ratio;
  if (s.periodic_x) {
    // The intruder must not touch its own periodic image, and a granule must pass beside it.
    if (!(d <= s.width_d0 - 1.0)) {
      fail(p + "diameter_ratio", num(d),
           "the intruder must fit the box: must be <= container.width_d0 - 1 = " +
               num(s.width_d0 - 1.0) + " with container.periodic_x = true");
    }
  } else if (!(d < s.width_d0)) {
    fail(p + "diameter_ratio", num(d),
         "the intruder must fit the box: must be < container.width_d0 = " + num(s.width_d0) +
             " with container.periodic_x = false");
  }
  const double a = floor_top_d0(s);
  if (!(in.height_d0 - d / 2 > a)) {
    fail(p + "height_d0", num(in.height_d0),
         "the intruder must start above the floor: must be > " + p +
             "diameter_ratio / 2 + "
             "A/d0 = " +
             approx(d / 2 + a) + " (" + floor_top_text(s) + ")");
  }
  if (!(in.height_d0 + d / 2 < s.ceiling_d0)) {
    fail(p + "height_d0", num(in.height_d0),
         "the intruder must start below the ceiling: must be < container.ceiling_d0 - " + p +
             "diameter_ratio / 2 = " + num(s.ceiling_d0 - d / 2));
  }
  if (in.x_d0) {
    const double x = *in.x_d0;
    if (s.periodic_x) {
      check(p + "x_d0", x, Range{0, false, s.width_d0, true}, "(container.periodic_x = true)");
    } else {  // in the container's frame (shaking walls carry the spot with them)
      check(p + "x_d0", x, Range{d / 2, true, s.width_d0 - d / 2, true},
            "(between the side walls: diameter_ratio / 2 < x_d0 < container.width_d0 - "
            "diameter_ratio / 2)");
    }
  }
  if (in.replaces != ReplaceRule::Highest && in.replaces != ReplaceRule::Nearest &&
      in.replaces != ReplaceRule::Random) {
    fail(p + "replaces", num(static_cast<long long>(in.replaces)),
         "must be highest, nearest or random");
  }
  if (in.granule_contact)
    check_contact(s, *in.granule_contact, p + "contact.granule.mu", p + "contact.granule.beta0",
                  p + "contact.granule.e0");
  if (in.wall_contact)
    check_contact(s, *in.wall_contact, p + "contact.wall.mu", p + "contact.wall.beta0",
                  p + "contact.wall.e0");
}

void validate_protocol_step(const Scene& s, const ProtocolStep& st, const std::string& prefix) {
  const std::string p = prefix + ".";
  check(p + "at_s", st.at_s, carried(limits::kProtocolAtS));
  check(p + "ramp_s", st.ramp_s, carried(limits::kRampS));
  if (st.frequency_hz) check(p + "frequency_hz", *st.frequency_hz, carried(limits::kFrequencyHz));
  if (st.gamma && st.amplitude_m) {
    fail(p + "amplitude_m", num(*st.amplitude_m),
         "give " + p + "gamma or " + p + "amplitude_m, not both");
  }
  if (st.gamma) check(p + "gamma", *st.gamma, carried(limits::kGamma));
  if (st.amplitude_m) {
    check(p + "amplitude_m", *st.amplitude_m, Range{0, false, s.ceiling_m(), true},
          "(below the ceiling; the resulting Gamma must be " + limits::kGamma.text() + ")");
  }
  if (st.horizontal_amplitude_m) {
    check(p + "horizontal_amplitude_m", *st.horizontal_amplitude_m,
          carried(limits::kHorizontalAmplitudeM));
  }
  if (st.horizontal_frequency_hz) {
    check(p + "horizontal_frequency_hz", *st.horizontal_frequency_hz,
          carried(limits::kFrequencyHz));
  }
}

void validate(const Scene& s) {
  // Single keys, in the order of the schema (config/main_experiment.yaml).
  check_name(s.name);

  check("container.width_d0", s.width_d0, Range{3, false, kMaxWidthD0, false});
  check("container.ceiling_d0", s.ceiling_d0, Range{0, true, kMaxCeilingD0, false});

  check("vibration.frequency_hz", s.frequency_hz, carried(limits::kFrequencyHz));
  check("vibration.gamma", s.gamma, carried(limits::kGamma));
  check("vibration.gravity_mps2", s.gravity_mps2, carried(limits::kGravityMps2));
  check("vibration.horizontal_amplitude_m", s.horizontal_amplitude_m,
        carried(limits::kHorizontalAmplitudeM));
  if (s.horizontal_amplitude_m > 0.0) {
    check("vibration.horizontal_frequency_hz", s.horizontal_frequency_hz,
          carried(limits::kFrequencyHz), "with vibration.horizontal_amplitude_m > 0");
    const double w = 2.0 * kPi * s.horizontal_frequency_hz;
    const double accel = s.horizontal_amplitude_m * w * w;
    if (!(accel <= limits::kMaxHorizontalAccelMps2)) {
      fail("vibration.horizontal_amplitude_m", num(s.horizontal_amplitude_m),
           "the horizontal acceleration A_x (2 pi f_x)^2 = " + approx(accel) +
               " m/s^2 must be <= " + approx(limits::kMaxHorizontalAccelMps2) +
               " (20 g; vibration.horizontal_frequency_hz = " + num(s.horizontal_frequency_hz) +
               ")");
    }
  } else {
    check("vibration.horizontal_frequency_hz", s.horizontal_frequency_hz, at_least(0));
  }
  check("vibration.horizontal_phase_rad", s.horizontal_phase_rad, Range{});

  if (s.num_granules < limits::kMinGranules || s.num_granules > limits::kMaxGranules) {
    fail("granule.count", num(static_cast<long long>(s.num_granules)),
         "must be an integer in [" + std::to_string(limits::kMinGranules) + ", " +
             std::to_string(limits::kMaxGranules) + "]");
  }
  check("granule.diameter_m", s.granule_diameter_m, carried(limits::kDiameterM));
  check("granule.mass_kg", s.granule_mass_kg, carried(limits::kMassKg));
  check("granule.inertia_factor", s.inertia_factor, Range{0, true, 1, false});

  check("initial.lattice_spacing_d0", s.lattice_spacing_d0, above(1),
        "(lattice neighbours must not touch)");
  check("initial.speed_mps", s.initial_speed_mps, at_least(0));
  // initial.seed: every 64-bit value is allowed.

  if (s.restitution != RestitutionModel::VelocityDependent &&
      s.restitution != RestitutionModel::Constant) {
    fail("contact.restitution", num(static_cast<long long>(s.restitution)),
         "must be velocity_dependent or constant");
  }
  check_contact(s, s.granule_granule, "contact.granule_granule.mu", "contact.granule_granule.beta0",
                "contact.granule_granule.e0");
  check_contact(s, s.granule_wall, "contact.granule_wall.mu", "contact.granule_wall.beta0",
                "contact.granule_wall.e0");
  check_contact(s, s.intruder_granule, "contact.intruder_granule.mu",
                "contact.intruder_granule.beta0", "contact.intruder_granule.e0");
  check_contact(s, s.intruder_wall, "contact.intruder_wall.mu", "contact.intruder_wall.beta0",
                "contact.intruder_wall.e0");
  check("contact.v0_mps", s.v0_mps, above(0));

  if (s.collapse != CollapseModel::VCrit && s.collapse != CollapseModel::TC) {
    fail("collapse.model", num(static_cast<long long>(s.collapse)), "must be vcrit or tc");
  }
  check("collapse.v_crit_mps", s.v_crit_mps, at_least(0));
  check("collapse.v_rebound_mps", s.v_rebound_mps, carried(limits::kVReboundMps));
  check("collapse.rest_speed_mps", s.rest_speed_mps, carried(limits::kRestSpeedMps));
  if (s.collapse == CollapseModel::TC) {
    check("collapse.tc_s", s.tc_s, above(0), "with collapse.model = tc");
  } else {
    check("collapse.tc_s", s.tc_s, at_least(0));
  }

  check("run.duration_s", s.duration_s, above(0));

  check("numerics.floor_tolerance_m", s.floor_tolerance_m,
        Range{0, true, kMaxFloorToleranceM, false});
  check("numerics.max_events_per_disk_per_ms", s.max_events_per_disk_per_ms,
        carried(limits::kWatchdogEventsPerMs));

  check("output.intruder_rate_hz", s.intruder_rate_hz, Range{0, true, kMaxRateHz, false});
  check("output.bed_state_rate_hz", s.bed_state_rate_hz, Range{0, true, kMaxRateHz, false});

  // Consistency between keys.
  const double a = floor_top_d0(s);
  if (!std::isfinite(a)) {
    fail("vibration.gamma", num(s.gamma),
         "the floor amplitude overflows: " + floor_top_text(s) + " must be finite");
  }
  const double columns = std::floor(s.width_d0 / s.lattice_spacing_d0);
  if (columns < 1) {
    fail("initial.lattice_spacing_d0", num(s.lattice_spacing_d0),
         "must be <= container.width_d0 = " + num(s.width_d0) + " (at least one lattice column)");
  }
  if (!rows_fit(s, 1)) {
    fail("container.ceiling_d0", num(s.ceiling_d0),
         "must be > A/d0 + 1.5 = " + approx(a + 1.5) +
             " to hold one lattice row above the floor (" + floor_top_text(s) + ")");
  }
  const auto cols = static_cast<long long>(columns);
  const long long rows_needed = (static_cast<long long>(s.num_granules) + cols - 1) / cols;
  if (!rows_fit(s, static_cast<double>(rows_needed))) {
    const long long rows = max_rows(s);
    fail("granule.count", num(static_cast<long long>(s.num_granules)),
         "more disks than fit the box (at most " + num(cols * rows) +
             " with these settings: " + num(cols) + " columns x " + num(rows) +
             " rows of initial.lattice_spacing_d0 = " + num(s.lattice_spacing_d0) +
             " in container.width_d0 = " + num(s.width_d0) + ", below container.ceiling_d0 = " +
             num(s.ceiling_d0) + ", above " + floor_top_text(s) + ")");
  }

  if (s.intruders.size() > limits::kMaxIntruders) {
    fail("intruders", num(static_cast<long long>(s.intruders.size())) + " entries",
         "at most " + std::to_string(limits::kMaxIntruders) + " intruders");
  }
  if (s.intruders.size() >= static_cast<std::size_t>(s.num_granules)) {
    fail("intruders", num(static_cast<long long>(s.intruders.size())) + " entries",
         "each intruder replaces a granule: must be fewer than granule.count = " +
             num(static_cast<long long>(s.num_granules)));
  }
  for (std::size_t k = 0; k < s.intruders.size(); ++k)
    validate_intruder(s, s.intruders[k], "intruders." + std::to_string(k));
  if (s.protocol.size() > limits::kMaxProtocolSteps) {
    fail("vibration.protocol", num(static_cast<long long>(s.protocol.size())) + " steps",
         "at most " + std::to_string(limits::kMaxProtocolSteps) + " steps");
  }
  for (std::size_t k = 0; k < s.protocol.size(); ++k) {
    const std::string prefix = "vibration.protocol." + std::to_string(k);
    validate_protocol_step(s, s.protocol[k], prefix);
    if (k > 0 && s.protocol[k].at_s < s.protocol[k - 1].at_s + s.protocol[k - 1].ramp_s) {
      fail(prefix + ".at_s", num(s.protocol[k].at_s),
           "steps must follow each other: must be >= the previous step's at_s + ramp_s = " +
               num(s.protocol[k - 1].at_s + s.protocol[k - 1].ramp_s));
    }
  }
}

}  // namespace vibrobed
