// Issue 9, "a bed that never stops": with the default settings (Scene{}) every scene the
// validator accepts and every live change the engine accepts runs to its end.
//
//  - the extremes grid of the issue, default settings, short runs;
//  - a property over random accepted scenes and random live requests (rapidcheck when
//    available, else a seeded generator): every run completes, with no overlap, no NaN and
//    nothing below the floor;
//  - a bed on a still floor comes to rest at a bounded number of events per simulated second
//    (events are deterministic: a behaviour bound, not a timing);
//  - each carried limit (vibrobed/core/limits.hpp): just inside accepted (and run), just
//    outside refused with a message naming the allowed range;
//  - the watchdog: per-disk counting, its hint never repeats what is set, no overflow.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/limits.hpp"
#include "vibrobed/core/scene.hpp"

#ifdef VIBROBED_HAVE_RAPIDCHECK
#include <rapidcheck.h>
#endif

namespace vibrobed {
namespace {

constexpr double kOverlapD0 = 1e-9;  // allowed overlap and boundary penetration, in d0

Scene bed() {
  Scene s;
  s.name = "never_stops";
  s.intruders.clear();
  return s;
}

/// Runs `s` to `duration_s` checking the geometry at `checks` instants; returns what failed
/// ("" when the run completed with every invariant holding). `live` may change the engine
/// at the check instants (k = check index).
std::string run_and_check(const Scene& s, double duration_s, int checks,
                          const std::function<void(Engine&, int)>& live = {}) {
  std::string bad;
  try {
    Engine e(s);
    const double d0 = s.granule_diameter_m;
    for (int k = 1; k <= checks; ++k) {
      e.advance_to(duration_s * k / checks);
      const test::Geometry g = test::check_geometry(e);
      std::ostringstream os;
      if (!g.finite) os << " non-finite state at t = " << e.time() << ";";
      if (g.max_overlap_m > kOverlapD0 * d0) os << " overlap " << g.max_overlap_m << " m;";
      if (g.max_floor_penetration_m > s.floor_tolerance_m + kOverlapD0 * d0)
        os << " below the floor by " << g.max_floor_penetration_m << " m;";
      if (g.max_ceiling_penetration_m > kOverlapD0 * d0) os << " above the ceiling;";
      if (g.max_wall_penetration_m > kOverlapD0 * d0) os << " outside the walls;";
      bad += os.str();
      if (!bad.empty()) return bad;
      if (live) live(e, k);
    }
    if (e.time() != duration_s) bad += " ended early;";
  } catch (const CollapseError& err) {
    bad += std::string(" CollapseError: ") + err.what();
  } catch (const SceneError& err) {
    bad += std::string(" SceneError: ") + err.what();
  }
  return bad;
}

// --- the extremes grid, default settings ------------------------------------------------------

struct Extreme {
  const char* what;
  std::function<void(Scene&)> set;
  double duration_s;
};

// The grid (8 of 10 stopped with the old default). Durations cover the first landing
// (t = 0.11-0.13 s) and the start of the resting or driven state.
TEST(NeverStopsGrid, ExtremesRunToTheEndWithTheDefaults) {
  const std::vector<Extreme> grid = {
      {"Gamma = 0", [](Scene& s) { s.gamma = 0.0; }, 0.2},
      {"Gamma = 1", [](Scene& s) { s.gamma = 1.0; }, 0.2},
      {"Gamma = 2", [](Scene& s) { s.gamma = 2.0; }, 0.5},
      {"Gamma = 5", [](Scene& s) { s.gamma = 5.0; }, 0.5},
      {"Gamma = 20, ceiling 400 d0",
       [](Scene& s) {
         s.gamma = 20.0;
         s.ceiling_d0 = 400;
       },
       0.4},
      {"f = 500 Hz", [](Scene& s) { s.frequency_hz = 500.0; }, 0.2},
      {"f = 1 Hz, ceiling 3000 d0",
       [](Scene& s) {
         s.frequency_hz = 1.0;
         s.ceiling_d0 = 3000;
       },
       1.0},
      {"e0 = 1 granule-granule", [](Scene& s) { s.granule_granule.e0 = 1.0; }, 0.5},
      {"e0 = 1 granule-wall", [](Scene& s) { s.granule_wall.e0 = 1.0; }, 0.5},
      {"e0 = 1 both", [](Scene& s) { s.granule_granule.e0 = s.granule_wall.e0 = 1.0; }, 0.5},
      {"e0 = 0 both (elastic)", [](Scene& s) { s.granule_granule.e0 = s.granule_wall.e0 = 0.0; },
       0.5},
      {"constant restitution, e0 = 1 (e = 0)",
       [](Scene& s) {
         s.restitution = RestitutionModel::Constant;
         s.granule_granule.e0 = s.granule_wall.e0 = 1.0;
       },
       0.5},
      {"constant restitution, e0 = 0 (e = 1)",
       [](Scene& s) {
         s.restitution = RestitutionModel::Constant;
         s.granule_granule.e0 = s.granule_wall.e0 = 0.0;
       },
       0.5},
      {"mu = 0", [](Scene& s) { s.granule_granule.mu = s.granule_wall.mu = 0.0; }, 0.5},
      {"mu = 10 (the carried maximum)",
       [](Scene& s) { s.granule_granule.mu = s.granule_wall.mu = limits::kMu.hi; }, 0.5},
      // Through the instant the old default stopped (t = 0.118 s); beyond, this 50-layer bed
      // rests and costs minutes per simulated second (docs/engine.md).
      {"densest lattice, N = 1455 (spacing 1.0001 d0, W = 30 d0)",
       [](Scene& s) {
         s.num_granules = 1455;
         s.lattice_spacing_d0 = 1.0001;
       },
       0.12},
  };
  for (const Extreme& x : grid) {
    Scene s = bed();
    x.set(s);
    ASSERT_NO_THROW(validate(s)) << x.what;
    const std::string bad = run_and_check(s, x.duration_s, 10);
    EXPECT_EQ(bad, "") << x.what;
    std::printf("[ grid     ] %s: %s\n", x.what, bad.empty() ? "ran to the end" : bad.c_str());
  }
}

// --- a bed on a still floor -------------------------------------------------------------------

// Gamma = 0: the bed lands (t = 0.12 s) and must come to rest and stay there at a bounded
// cost. Before the rest state (docs/engine.md) the minimum rebound kept every disk hopping:
// 7.5e6 events per simulated second for seed 1, N = 180. With it the bed freezes once every
// disk is slower than collapse.rest_speed_mps; the bound below (2e5 events per simulated
// second over 0.3-2.3 s, the end of the settling included) fails without it.
TEST(NeverStopsRest, StillFloorBedComesToRestAtABoundedEventRate) {
  Scene s = bed();
  s.gamma = 0.0;
  Engine e(s);
  e.advance_to(0.3);  // landed
  const std::uint64_t events0 = e.stats().events.total();
  auto com_y = [&e] {
    double y = 0.0;
    for (const DiskState& d : e.snapshot()) y += d.position_m.y();
    return y / static_cast<double>(e.num_disks());
  };
  const double y0 = com_y();
  e.advance_to(2.3);
  const double events_per_sim_s =
      static_cast<double>(e.stats().events.total() - events0) / (e.time() - 0.3);
  std::printf(
      "[ rest     ] Gamma = 0: %.3g events per simulated second (0.3-2.3 s), at rest: %s, "
      "centre of mass %.6g -> %.6g d0\n",
      events_per_sim_s, e.resting() ? "yes" : "no", y0 / s.granule_diameter_m,
      com_y() / s.granule_diameter_m);
  EXPECT_TRUE(e.resting()) << "the bed is not at rest";
  EXPECT_EQ(e.kinetic_energy_J(), 0.0);
  EXPECT_NEAR(com_y(), y0, 0.05 * s.granule_diameter_m) << "the bed still settles";
  EXPECT_LT(events_per_sim_s, 2e5);
}

// --- property: random accepted scenes and live requests -------------------------------------

struct RandomCase {
  int n = 50, width_d0 = 20, periodic = 1, f_log_milli = 1000, gamma_centi = 360, e0_centi = 40,
      mu_deci = 2, constant = 0, live_f_log_milli = 1000, live_gamma_centi = 360, intruder = 0,
      d_deci = 30, m_log_deci = 0;
  bool tc_smooth = true;  // collapse.tc_smooth

  static double freq(int log_milli) { return std::pow(10.0, log_milli / 1000.0); }  // 1..500
  Scene scene() const {
    Scene s = bed();
    s.num_granules = n;
    s.width_d0 = width_d0;
    s.periodic_x = periodic != 0;
    s.frequency_hz = std::min(limits::kFrequencyHz.hi, freq(f_log_milli));
    s.gamma = gamma_centi / 100.0;
    s.restitution = constant ? RestitutionModel::Constant : RestitutionModel::VelocityDependent;
    s.granule_granule.e0 = s.granule_wall.e0 = e0_centi / 100.0;
    s.granule_granule.mu = s.granule_wall.mu = mu_deci / 10.0;
    s.tc_smooth = tc_smooth;
    // A ceiling above both the start and the live vibration's floor, with room to fly.
    const double g = s.gravity_mps2, d0 = s.granule_diameter_m;
    auto amp_d0 = [&](double f, double gamma) { return gamma * g / std::pow(2 * kPi * f, 2) / d0; };
    const double a_max = std::max(amp_d0(s.frequency_hz, s.gamma), live_amp_d0());
    const double rows = std::ceil(n / std::floor(s.width_d0 / s.lattice_spacing_d0));
    s.ceiling_d0 = std::max(200.0, 2.0 * a_max + 2.0 * rows * s.lattice_spacing_d0 + 60.0);
    return s;
  }
  double live_f() const { return std::min(limits::kFrequencyHz.hi, freq(live_f_log_milli)); }
  double live_gamma() const { return live_gamma_centi / 100.0; }
  double live_amp_d0() const {
    return live_gamma() * 9.8 / std::pow(2 * kPi * live_f(), 2) / 1.5e-3;
  }
  std::string text() const {
    const Scene s = scene();
    std::ostringstream os;
    os << "N = " << n << ", W = " << width_d0 << " d0, " << (periodic ? "periodic" : "walls")
       << ", f = " << s.frequency_hz << " Hz, Gamma = " << s.gamma << ", e0 = " << e0_centi / 100.0
       << (constant ? " (constant)" : "") << ", mu = " << mu_deci / 10.0 << ", ceiling "
       << s.ceiling_d0 << " d0; live f = " << live_f() << " Hz, Gamma = " << live_gamma();
    if (intruder)
      os << ", intruder d = " << d_deci / 10.0 << " m = " << std::pow(10.0, m_log_deci / 10.0);
    return os.str();
  }
};

/// The property: an accepted scene and accepted live requests run 0.3 s to the end with the
/// invariants holding. A clean CollapseError is reported in `stopped` (when given) instead of
/// failing: the property counts them (see the test).
std::string case_fails(const RandomCase& r, std::string* stopped = nullptr) {
  const Scene s = r.scene();
  try {
    validate(s);
  } catch (const SceneError& e) {
    return "generator produced an invalid scene (" + r.text() + "): " + e.what();
  }
  std::string refused;
  const std::string bad = run_and_check(s, 0.3, 6, [&](Engine& e, int k) {
    if (k == 2) {
      try {
        e.request_vibration_exact(r.live_f(), r.live_gamma());
      } catch (const std::invalid_argument& err) {
        refused += std::string(" vibration refused: ") + err.what() + ";";
      }
    }
    if (k == 3 && r.intruder) {
      const double d = std::min(r.d_deci / 10.0, s.width_d0 - 1.0);
      const double a_d0 = e.floor().amplitude_m / s.granule_diameter_m;
      const double height = s.ceiling_d0 - 0.5 * d - 5.0;
      const IntruderRequest q =
          e.request_intruder(d, std::pow(10.0, r.m_log_deci / 10.0), height, e.time());
      if (!q.accepted && height - 0.5 * d > a_d0 + 1.0)
        refused += " intruder refused: " + q.message + ";";
    }
  });
  if (!refused.empty()) return r.text() + ":" + refused;  // the generator stays inside
  if (stopped && bad.rfind(" CollapseError", 0) == 0) {
    *stopped = r.text() + ":" + bad;
    return std::string();
  }
  return bad.empty() ? std::string() : r.text() + ":" + bad;
}

#ifdef VIBROBED_HAVE_RAPIDCHECK
TEST(NeverStopsProperty, AcceptedScenesAndLiveRequestsRunToTheEnd) {
  // Fixed: the same cases on every run. Larger studies (docs/engine.md) set
  // VIBROBED_PROPERTY_SEED and VIBROBED_PROPERTY_CASES.
  auto env = [](const char* name, unsigned long long fallback) {
    const char* v = std::getenv(name);
    return v ? std::strtoull(v, nullptr, 10) : fallback;
  };
  rc::detail::TestParams params;
  params.seed = env("VIBROBED_PROPERTY_SEED", 20261215);
  params.maxSuccess = static_cast<int>(env("VIBROBED_PROPERTY_CASES", 20));
  params.maxSize = 100;
  rc::detail::TestMetadata meta;
  meta.id = "NeverStopsProperty/AcceptedScenesAndLiveRequests";
  meta.description = "accepted scenes and live requests run to the end";
  int runs = 0;
  std::vector<std::string> stops;
  const auto result = rc::detail::checkTestable(
      [&]() {
        RandomCase r;
        r.n = *rc::gen::inRange(1, 201);
        r.width_d0 = *rc::gen::inRange(3, 61);
        r.periodic = *rc::gen::inRange(0, 2);
        r.f_log_milli = *rc::gen::inRange(0, 2700);  // 1 .. 500 Hz
        r.gamma_centi = *rc::gen::inRange(0, 2001);
        r.e0_centi = *rc::gen::inRange(0, 101);
        r.mu_deci = *rc::gen::inRange(0, 101);  // 0 .. 10
        r.constant = *rc::gen::inRange(0, 2);
        r.live_f_log_milli = *rc::gen::inRange(0, 2700);
        r.live_gamma_centi = *rc::gen::inRange(0, 2001);
        r.intruder = *rc::gen::inRange(0, 2);
        r.d_deci = *rc::gen::inRange(1, 151);
        r.m_log_deci = *rc::gen::inRange(-30, 41);  // 1e-3 .. 1e4 m0
        ++runs;
        std::string stop;
        RC_ASSERT(case_fails(r, &stop) == std::string());
        if (!stop.empty()) stops.push_back(stop);
      },
      meta, params);
  std::ostringstream os;
  rc::detail::printResultMessage(result, os);
  EXPECT_TRUE(result.template is<rc::detail::SuccessResult>()) << os.str();
  std::printf(
      "[ property ] seed %llu: %d accepted scenes with live requests: invariants held; %zu "
      "stopped\n",
      static_cast<unsigned long long>(params.seed), runs, stops.size());
  for (const std::string& stop : stops)
    std::printf("[ stopped  ] %s\n", stop.substr(0, 400).c_str());
  // The target: 0. Before the jammed-contact treatment (engine_jam.cpp) 2 of these 20
  // stopped (mu in [0, 2]; both periodic, 4 and 21 d0 wide: rings of disks filling the box,
  // and a disk pinned between the ceiling and a light intruder). With mu in [0, 10], before
  // smooth TC collisions (collapse.tc_smooth), 18 of 300 stopped with rapidcheck seed 1, most
  // in frictional floor-wall corners; with them and the fixes of NeverStopsCases, 0 of 10,800
  // (seeds 1-36; docs/engine.md, "Frictional corners").
  EXPECT_EQ(stops.size(), 0u);
}
#else
TEST(NeverStopsProperty, AcceptedScenesAndLiveRequestsRunToTheEnd) {
  test::Rng rng(20261215);
  for (int k = 0; k < 20; ++k) {
    RandomCase r;
    r.n = rng.integer(1, 200);
    r.width_d0 = rng.integer(3, 60);
    r.periodic = rng.integer(0, 1);
    r.f_log_milli = rng.integer(0, 2699);
    r.gamma_centi = rng.integer(0, 2000);
    r.e0_centi = rng.integer(0, 100);
    r.mu_deci = rng.integer(0, 100);
    r.constant = rng.integer(0, 1);
    r.live_f_log_milli = rng.integer(0, 2699);
    r.live_gamma_centi = rng.integer(0, 2000);
    r.intruder = rng.integer(0, 1);
    r.d_deci = rng.integer(1, 150);
    r.m_log_deci = rng.integer(-30, 40);
    std::string stop;
    EXPECT_EQ(case_fails(r, &stop), "");
    EXPECT_EQ(stop, "");
  }
}
#endif

// --- cases the property found ---------------------------------------------------------------

/// A random case as the property prints it: "[f gamma e0 mu constant live_f live_gamma
/// intruder d m] N = n, W = w d0, walls|periodic".
RandomCase printed(std::vector<int> v, int n, int width_d0, bool periodic) {
  RandomCase r;
  r.f_log_milli = v[0], r.gamma_centi = v[1], r.e0_centi = v[2], r.mu_deci = v[3];
  r.constant = v[4], r.live_f_log_milli = v[5], r.live_gamma_centi = v[6], r.intruder = v[7];
  r.d_deci = v[8], r.m_log_deci = v[9];
  r.n = n, r.width_d0 = width_d0, r.periodic = periodic;
  return r;
}

// A vibration started on a still floor starts at the floor's mean, rising: the floor's height
// is continuous (it jumped to -A cos(phase) at the old phase, into the bed) and so is the
// bed's: no disk ends below it.
TEST(NeverStopsCases, VibrationFromAStillFloorStartsAtItsMean) {
  Scene s = bed();
  s.gamma = 0.0;
  Engine e(s);
  e.advance_to(0.3);  // landed and frozen
  const VibrationChange c = e.request_vibration_exact(7.0, 0.9);
  EXPECT_EQ(c.applies_from_s, e.time()) << "a still floor's change applies at once";
  e.advance_to(e.time() + 1e-9);
  const double a = e.floor().amplitude_m;
  ASSERT_GT(a, 0.0);
  EXPECT_LT(std::abs(e.floor_y(e.time())), 1e-6 * a) << "the floor jumped";
  EXPECT_GT(e.floor_vy(e.time()), 0.99 * a * 2 * kPi * 7.0) << "it must start rising";
  for (int k = 1; k <= 20; ++k) {
    e.advance_to(0.3 + 0.01 * k);
    const test::Geometry g = test::check_geometry(e);
    EXPECT_LE(g.max_floor_penetration_m, s.floor_tolerance_m + kOverlapD0 * s.granule_diameter_m);
  }
}

// Frictional floor-wall corners (docs/engine.md, "Frictional corners"): a disk wedged between
// the rising floor and a side wall, each collision elastic (TC, or e0 = 0) and frictional,
// trades spin and motion between the two contacts every 3e-9 s. Smooth TC collisions
// (collapse.tc_smooth, the default) carry these walled scenes; rough ones stop them (so the
// test can fail). Found with mu drawn from [0, 10], rapidcheck seeds 1 and 12.
TEST(NeverStopsCases, FrictionalCornersRunWithSmoothTcAndStopWithout) {
  const std::vector<RandomCase> corners = {
      printed({693, 16, 0, 28, 0, 1027, 383, 0, 52, -1}, 36, 4, false),        // e0 = 0, mu 2.8
      printed({334, 174, 16, 14, 0, 78, 150, 0, 2, -12}, 52, 4, false),        // mu 1.4
      printed({1051, 844, 44, 59, 0, 252, 1218, 0, 47, -24}, 104, 19, false),  // mu 5.9
  };
  for (RandomCase r : corners) {
    std::string stop;
    EXPECT_EQ(case_fails(r, &stop), "");
    EXPECT_EQ(stop, "") << "smooth TC";
    r.tc_smooth = false;
    stop.clear();
    EXPECT_EQ(case_fails(r, &stop), "");
    EXPECT_NE(stop, "") << r.text() << ": ran with rough TC collisions: the test lost its scene";
  }
}

// More stops and one invariant failure the wider property found (each fixed, docs/engine.md):
//  - rows filling a periodic box on a floor that decelerates faster than g: a cluster pushed
//    a member into the floor, which the jammed-contact treatment then left out;
//  - a ring of two disks, whose slack was just above the touching gap, and its elastic twin;
//  - a floor fast enough to step over its contact with a disk;
//  - a bed on a still floor (Gamma = 0) given a vibration: the floor started at the old
//    phase, -A cos(phase) away from its rest position, inside the disks on it.
TEST(NeverStopsCases, FloorInClustersAndVibrationFromAStillFloor) {
  const std::vector<RandomCase> cases = {
      printed({1312, 926, 30, 31, 1, 134, 1361, 1, 47, -19}, 154, 3, true),
      printed({194, 421, 52, 19, 0, 382, 1382, 0, 71, -10}, 170, 6, true),
      printed({418, 0, 13, 0, 0, 221, 4, 0, 1, -30}, 1, 3, false),  // was 0.12 d0 below the floor
      printed({430, 0, 13, 0, 0, 251, 32, 0, 18, -17}, 62, 13, false),
      // A light 3 d0 intruder and a granule filling a 4 d0 periodic box: a ring of two with
      // 1.5e-12 m of slack, crossed 3e11 times per second (kBurstTouchGapD0).
      printed({1483, 648, 32, 12, 0, 453, 1173, 1, 69, -17}, 60, 4, true),
      // The same ring with elastic disks (e0 = 0): no collapse rule, so no cluster before a
      // burst counted.
      printed({1364, 802, 0, 47, 0, 322, 210, 1, 97, -1}, 98, 4, true),
      // A floor rising at 19 m/s (Gamma = 15.2 at 1.24 Hz) passed through a disk closing at
      // 12.8 m/s: the floor root finder stepped over a contact (floor_root_finder_test.cpp).
      printed({349, 769, 26, 16, 0, 95, 1522, 0, 115, -29}, 66, 8, false),
  };
  for (const RandomCase& r : cases) {
    std::string stop;
    EXPECT_EQ(case_fails(r, &stop), "");
    EXPECT_EQ(stop, "");
  }
}

// --- the limits: just inside accepted and run, just outside refused -------------------------

struct Limit {
  const char* key;
  std::function<void(Scene&, double)> set;
  limits::Interval range;
};

std::string range_text(const limits::Interval& r) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "in [%g, %g]", r.lo, r.hi);
  return buf;
}

TEST(NeverStopsLimits, ValidatorWalksEveryCarriedLimit) {
  const std::vector<Limit> walk = {
      {"vibration.frequency_hz", [](Scene& s, double x) { s.frequency_hz = x; },
       limits::kFrequencyHz},
      {"vibration.gamma", [](Scene& s, double x) { s.gamma = x; }, limits::kGamma},
      {"contact.granule_granule.e0", [](Scene& s, double x) { s.granule_granule.e0 = x; },
       limits::kE0},
      {"contact.granule_wall.e0", [](Scene& s, double x) { s.granule_wall.e0 = x; }, limits::kE0},
      {"contact.granule_granule.mu", [](Scene& s, double x) { s.granule_granule.mu = x; },
       limits::kMu},
      {"contact.granule_wall.mu", [](Scene& s, double x) { s.granule_wall.mu = x; }, limits::kMu},
      {"granule.diameter_m",
       [](Scene& s, double x) {
         s.granule_diameter_m = x;
         s.ceiling_d0 = 2e4;  // A/d0 grows as d0 shrinks
       },
       limits::kDiameterM},
      {"granule.mass_kg", [](Scene& s, double x) { s.granule_mass_kg = x; }, limits::kMassKg},
      {"collapse.v_rebound_mps", [](Scene& s, double x) { s.v_rebound_mps = x; },
       limits::kVReboundMps},
      {"collapse.rest_speed_mps", [](Scene& s, double x) { s.rest_speed_mps = x; },
       limits::kRestSpeedMps},
      {"numerics.max_events_per_disk_per_ms",
       [](Scene& s, double x) { s.max_events_per_disk_per_ms = x; }, limits::kWatchdogEventsPerMs},
      {"intruders.0.mass_ratio",
       [](Scene& s, double x) {
         s.intruders.assign(1, IntruderSpec{});
         s.intruders.at(0).diameter_ratio = 3;
         s.intruders.at(0).mass_ratio = x;
       },
       limits::kIntruderMassRatio},
  };
  for (const Limit& l : walk) {
    for (const double inside : {l.range.lo, l.range.hi}) {
      Scene s = bed();
      if (std::string(l.key) == "vibration.frequency_hz" && inside < 2) s.ceiling_d0 = 3000;
      l.set(s, inside);
      EXPECT_NO_THROW(validate(s)) << l.key << " = " << inside;
    }
    const double below = l.range.lo == 0.0 ? -1e-9 : l.range.lo * (1 - 1e-9);
    const double above = l.range.hi * (1 + 1e-9);
    for (const double outside : {below, above, std::nan("")}) {
      Scene s = bed();
      l.set(s, outside);
      try {
        validate(s);
        ADD_FAILURE() << l.key << " = " << outside << " accepted";
      } catch (const SceneError& e) {
        const std::string msg = e.what();
        EXPECT_EQ(e.key(), l.key) << msg;
        EXPECT_NE(msg.find(range_text(l.range)), std::string::npos)
            << l.key << ": the message must name the range " << range_text(l.range) << ": " << msg;
        EXPECT_LT(msg.size(), 400u) << msg;  // %g-style numbers, never 309 digits
      }
    }
  }
  // Counts: N in [1, kMaxGranules].
  Scene s = bed();
  s.num_granules = limits::kMaxGranules + 1;
  s.width_d0 = 1e4;
  EXPECT_THROW(validate(s), SceneError);
  s.num_granules = limits::kMaxGranules;
  s.lattice_spacing_d0 = 1.0001;
  EXPECT_NO_THROW(validate(s));
  // The examples.
  s = bed();
  s.granule_diameter_m = 1e300;
  try {
    validate(s);
    ADD_FAILURE() << "granule.diameter_m = 1e300 accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("1e+300"), std::string::npos) << e.what();
  }
  s = bed();
  s.max_events_per_disk_per_ms = 1e18;
  EXPECT_THROW(validate(s), SceneError);
}

// The limits that have to run, not only validate: the range's ends run to the end.
TEST(NeverStopsLimits, EndsOfTheVibrationRangeRun) {
  Scene s = bed();
  s.frequency_hz = limits::kFrequencyHz.hi;
  s.gamma = limits::kGamma.hi;
  EXPECT_EQ(run_and_check(s, 0.2, 4), "") << "f = 500 Hz, Gamma = 20";
  s = bed();
  s.frequency_hz = limits::kFrequencyHz.lo;
  s.gamma = limits::kGamma.lo;
  EXPECT_EQ(run_and_check(s, 0.2, 4), "") << "f = 1 Hz, Gamma = 0";
}

TEST(NeverStopsLimits, LiveRequestsAskTheSameLimits) {
  Scene s = bed();
  Engine e(s);
  e.advance_to(0.05);
  // Just inside: accepted.
  EXPECT_NO_THROW(e.request_vibration(limits::kFrequencyHz.hi, 3.6, 0.0));
  EXPECT_NO_THROW(e.request_vibration_exact(10.0, limits::kGamma.hi));
  EXPECT_NO_THROW(e.request_vibration_exact(10.0, limits::kGamma.lo));
  // Just outside: refused, naming the range.
  auto refused = [&](const std::function<void()>& request, const std::string& range) {
    try {
      request();
      ADD_FAILURE() << "accepted, expected a refusal naming " << range;
    } catch (const std::invalid_argument& err) {
      EXPECT_NE(std::string(err.what()).find(range), std::string::npos) << err.what();
    }
  };
  const std::string f_range = limits::kFrequencyHz.text(), g_range = limits::kGamma.text();
  refused([&] { e.request_vibration(limits::kFrequencyHz.hi * (1 + 1e-9), 3.6, 0.0); }, f_range);
  refused([&] { e.request_vibration(1e5, 0.0, 0.0); }, f_range);
  refused([&] { e.request_vibration_exact(limits::kFrequencyHz.lo * (1 - 1e-9), 1.0); }, f_range);
  refused([&] { e.request_vibration_exact(10.0, limits::kGamma.hi * (1 + 1e-9)); }, g_range);
  refused([&] { e.request_vibration_exact(10.0, -1e-9); }, g_range);
  // Intruder: the mass and size ranges.
  const std::string m_range = limits::kIntruderMassRatio.text();
  const std::string d_range = limits::kIntruderDiameterRatio.text();
  IntruderRequest r = e.request_intruder(3.0, 1e30, 40.0, e.time());
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find(m_range), std::string::npos) << r.message;
  r = e.request_intruder(3.0, limits::kIntruderMassRatio.lo * (1 - 1e-9), 40.0, e.time());
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find(m_range), std::string::npos) << r.message;
  r = e.request_intruder(limits::kIntruderDiameterRatio.lo * (1 - 1e-9), 1.0, 40.0, e.time());
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find(d_range), std::string::npos) << r.message;
  // The ends of the mass range are accepted and run.
  for (double m : {limits::kIntruderMassRatio.lo, limits::kIntruderMassRatio.hi}) {
    Engine e2(s);
    e2.advance_to(0.3);
    const IntruderRequest ok = e2.request_intruder(7.0, m, 40.0, e2.time());
    EXPECT_TRUE(ok.accepted) << ok.message;
    EXPECT_NO_THROW(e2.advance_to(0.7)) << "m_I/m0 = " << m;
    EXPECT_TRUE(e2.intruder_index().has_value());
  }
}

// --- the watchdog -----------------------------------------------------------------------------

// No remedy at all (vcrit, v_crit = 0, no minimum rebound, constant e = 0.2): the first
// landing is a Zeno cascade (floor bounces shrink geometrically). With e = 0, the scene this
// test used before, it no longer is: plastic pairs are left at a round-off closing speed,
// which pair_contact_time ignores. The ratio below depends on how many disks cascade at
// once: 3.0 here; 8.1 at e = 0.5, where the whole floor layer cascades together (measured
// with a scratch loop over e0, docs/engine.md "The watchdog"). The per-disk watchdog fires after at
// most limit x (disks in the cascade) events, so the events before it fires do not grow with N
// (bounded wall time). The hint names a remedy that is not set.
TEST(NeverStopsWatchdog, FiresAfterABoundedNumberOfEventsWhateverN) {
  std::vector<std::uint64_t> events;
  for (int n : {180, 1800}) {
    Scene s = bed();
    s.num_granules = n;
    s.width_d0 = n == 180 ? 30 : 300;  // the same 12 layers, 10x wider
    s.collapse = CollapseModel::VCrit;
    s.v_crit_mps = 0.0;
    s.v_rebound_mps = 0.0;
    s.restitution = RestitutionModel::Constant;
    s.granule_granule.e0 = s.granule_wall.e0 = 0.8;  // e = 0.2
    s.max_events_per_disk_per_ms = 2000;
    Engine e(s);
    std::string message;
    try {
      e.advance_to(1.0);
    } catch (const CollapseError& err) {
      message = err.what();
    }
    ASSERT_FALSE(message.empty()) << "N = " << n << ": no CollapseError";
    EXPECT_NE(message.find("engine time t = "), std::string::npos) << message;
    EXPECT_NE(message.find("try collapse.model: tc"), std::string::npos) << message;
    events.push_back(e.stats().events.total());
    std::printf("[ watchdog ] N = %d: fired at t = %.6f s after %llu events\n", n, e.time(),
                static_cast<unsigned long long>(events.back()));
  }
  // Ten times the disks: not ten times the events before the watchdog fires.
  EXPECT_LT(static_cast<double>(events[1]), 5.0 * static_cast<double>(events[0]));
}

TEST(NeverStopsWatchdog, HintNeverSuggestsWhatIsSet) {
  // The old default's cascade at Gamma = 2 (TC alone): the hint is the minimum rebound.
  Scene s = bed();
  s.tc_s = 1e-5;
  s.v_rebound_mps = 0.0;
  s.gamma = 2.0;
  s.max_events_per_disk_per_ms = 500;
  std::string message;
  try {
    Engine e(s);
    e.advance_to(2.0);
  } catch (const CollapseError& err) {
    message = err.what();
  }
  if (!message.empty()) {
    EXPECT_NE(message.find("try collapse.v_rebound_mps: 0.01"), std::string::npos) << message;
  }
  // With the minimum rebound already set and a tiny watchdog, the hint goes one step up.
  s = bed();
  s.max_events_per_disk_per_ms = 3;
  message.clear();
  try {
    Engine e(s);
    e.advance_to(0.2);
  } catch (const CollapseError& err) {
    message = err.what();
  }
  ASSERT_FALSE(message.empty());
  EXPECT_EQ(message.find("try collapse.v_rebound_mps: 0.01 "), std::string::npos) << message;
  EXPECT_NE(message.find("try collapse.v_rebound_mps: 0.03"), std::string::npos) << message;
  EXPECT_NE(message.find("numerics.max_events_per_disk_per_ms: 30"), std::string::npos) << message;
}

// The watchdog never changes a run that completes: the gauge of the main scene stays far
// below the limit.
TEST(NeverStopsWatchdog, MainSceneGaugeFarBelowTheLimit) {
  Scene s;
  s.duration_s = 1.0;
  Engine e(s);
  e.advance_to(1.0);
  std::printf("[ watchdog ] main scene, 1 s: at most %llu events of one disk within 1 ms\n",
              static_cast<unsigned long long>(e.stats().max_disk_events_per_ms));
  EXPECT_LT(static_cast<double>(e.stats().max_disk_events_per_ms),
            0.05 * s.max_events_per_disk_per_ms);
}

}  // namespace
}  // namespace vibrobed
