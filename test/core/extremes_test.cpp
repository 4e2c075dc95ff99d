// The engine at the extremes of its parameters (docs/design.md section 3, docs/tradeoff.md
// "Extremes"), a property over random valid scenes, and convergence in the accuracy knobs.
//
// Every run is checked at many instants through Engine::snapshot(): no pair overlaps by more
// than 1e-9 d0 (periodic images included), no disk is below the floor by more than the floor
// tolerance (+ 1e-9 d0), above the ceiling or outside the side walls, every number is finite,
// and the energy balance closes to round-off. Every run here must complete, with a bounded
// number of events per disk and period, and most also check a physical property of the state
// it ends in; the collapse knobs are set explicitly (bed()), so a change of the defaults does
// not change what is tested. (The watchdog's clean stop of a Zeno cascade is tested in
// engine_test.cpp, EngineWatchdog.) A wall-clock guard between the checks is only a safety net
// against a hang, not the assertion.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/limits.hpp"
#include "vibrobed/core/scene.hpp"
#include "vibrobed/io/presets.hpp"

#ifdef VIBROBED_HAVE_RAPIDCHECK
#include <rapidcheck.h>
#endif

namespace vibrobed {
namespace {

using test::check_geometry;
using test::Geometry;

constexpr double kOverlapD0 = 1e-9;  // allowed overlap and boundary penetration, in d0
/// "A bounded number of events": at most this many per disk per ms of simulated time between
/// two checks. The main scene peaks below 20 at its first landing and runs at about 0.8; the
/// watchdog's default limit is 500.
constexpr double kMaxEventsPerDiskPerMs = 200;

/// The main experiment's bed without its intruder (the base of most extremes), with the
/// collapse knobs of this suite set explicitly: TC model, t_c = 1e-5 s, v_crit = 1e-6 m/s, no
/// minimum rebound, watchdog 20000 events of one disk per ms (the default: since issue 9 the
/// watchdog counts the events of each disk, not the bed's average).
Scene bed() {
  Scene s;
  s.name = "extreme";
  s.intruders.clear();
  s.collapse = CollapseModel::TC;
  s.tc_s = 1e-5;
  s.v_crit_mps = 1e-6;
  s.v_rebound_mps = 0.0;
  s.max_events_per_disk_per_ms = 20000;
  return s;
}

/// What a checked run saw.
struct Checked {
  bool collapsed = false;
  std::string message;  ///< the CollapseError's text
  bool timed_out = false;
  double t_end_s = 0.0;
  int checks = 0;
  Geometry worst;
  double worst_energy_error_rel = 0.0;
  std::uint64_t events = 0;
  double events_per_disk_per_period = 0.0;
  /// The highest event rate between two checks (at least 1 ms apart), per disk per ms of
  /// simulated time: the main scene stays below about 20 at its first landing.
  double max_events_per_disk_per_ms = 0.0;
  double wall_s = 0.0;
  bool intruder_inserted = false;
  // The state at the end (granules only): mean centre height and highest top above the mean
  // floor in d0, and mean kinetic energy per granule in units of m0 g d0.
  double final_mean_y_d0 = 0.0;
  double final_max_top_d0 = 0.0;
  double final_ke_per_mgd = 0.0;
  std::uint64_t ceiling_events = 0;
  /// Mean granule centre height above the mean floor [d0], averaged over the checks of the
  /// second half of the run.
  double late_mean_y_d0 = 0.0;
};

/// Mean centre height of the granules above the mean floor, in d0.
double mean_granule_y_d0(const Engine& e) {
  double sum = 0.0;
  int n = 0;
  for (const DiskState& d : e.snapshot()) {
    if (d.intruder) continue;
    sum += d.position_m.y();
    ++n;
  }
  return sum / std::max(n, 1) / e.granule_diameter_m();
}

/// The wall-clock safety net is multiplied by VIBROBED_TEST_TIME_SCALE (scripts/sanitize.sh
/// sets it: Debug with sanitizers is much slower). It never decides a test's verdict on its own
/// in a normal build: the watchdog does.
double time_scale() {
  const char* env = std::getenv("VIBROBED_TEST_TIME_SCALE");
  const double v = env ? std::atof(env) : 1.0;
  return v > 0 ? v : 1.0;
}

/// Energy scale of a scene: the bed lifted by max(d0, A) plus the floor's peak speed squared.
double energy_scale_J(const Scene& s) {
  const double A = s.amplitude_m();
  const double v = A * 2.0 * kPi * s.frequency_hz;
  const double m = s.num_granules * s.granule_mass_kg *
                   (!s.intruders.empty() ? std::max(1.0, s.intruders.at(0).mass_ratio) : 1.0);
  return m * (s.gravity_mps2 * std::max(s.granule_diameter_m, A) + v * v + 1e-4);
}

/// Runs `scene` to `duration_s`, checking the invariants at `checks` evenly spaced instants.
Checked run_checked(const Scene& scene, double duration_s, int checks, double wall_guard_s = 30.0) {
  Checked c;
  Engine e(scene);
  const auto start = std::chrono::steady_clock::now();
  const double scale = energy_scale_J(scene);
  wall_guard_s *= time_scale();
  auto note = [&](const Geometry& g) {
    c.worst.max_overlap_m = std::max(c.worst.max_overlap_m, g.max_overlap_m);
    c.worst.max_floor_penetration_m =
        std::max(c.worst.max_floor_penetration_m, g.max_floor_penetration_m);
    c.worst.max_ceiling_penetration_m =
        std::max(c.worst.max_ceiling_penetration_m, g.max_ceiling_penetration_m);
    c.worst.max_wall_penetration_m =
        std::max(c.worst.max_wall_penetration_m, g.max_wall_penetration_m);
    c.worst.finite = c.worst.finite && g.finite;
  };
  note(check_geometry(e));
  double t_prev = 0.0;
  std::uint64_t events_prev = 0;
  int late = 0;
  for (int k = 1; k <= checks; ++k) {
    try {
      e.advance_to(duration_s * k / checks);
    } catch (const CollapseError& err) {
      c.collapsed = true;
      c.message = err.what();
      break;
    }
    ++c.checks;
    note(check_geometry(e));
    if (2 * k > checks) {
      c.late_mean_y_d0 += mean_granule_y_d0(e);
      ++late;
    }
    if (e.time() - t_prev >= 1e-3 * (1.0 - 1e-9)) {
      const double rate = static_cast<double>(e.stats().events.total() - events_prev) /
                          (static_cast<double>(e.num_disks()) * (e.time() - t_prev) * 1e3);
      c.max_events_per_disk_per_ms = std::max(c.max_events_per_disk_per_ms, rate);
      t_prev = e.time();
      events_prev = e.stats().events.total();
    }
    c.worst_energy_error_rel =
        std::max(c.worst_energy_error_rel, std::abs(e.energy_balance_error_J()) / scale);
    if (!std::isfinite(e.energy_balance_error_J())) c.worst_energy_error_rel = kInf;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >
        wall_guard_s) {
      c.timed_out = true;
      break;
    }
  }
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  c.t_end_s = e.time();
  c.events = e.stats().events.total();
  const double periods = std::max(e.time(), 1e-300) * scene.frequency_hz;
  c.events_per_disk_per_period =
      static_cast<double>(c.events) / (static_cast<double>(e.num_disks()) * std::max(periods, 1.0));
  c.intruder_inserted = e.intruder_index().has_value();
  const double d0 = scene.granule_diameter_m;
  int granules = 0;
  for (const DiskState& d : e.snapshot()) {
    if (d.intruder) continue;
    ++granules;
    c.final_mean_y_d0 += d.position_m.y() / d0;
    c.final_max_top_d0 = std::max(c.final_max_top_d0, (d.position_m.y() + d.radius_m) / d0);
    c.final_ke_per_mgd += 0.5 * d.mass_kg * d.velocity_mps.squaredNorm() /
                          (scene.granule_mass_kg * std::max(scene.gravity_mps2, 1e-300) * d0);
  }
  c.ceiling_events = e.stats().events.ceiling;
  c.late_mean_y_d0 /= std::max(late, 1);
  c.final_mean_y_d0 /= std::max(granules, 1);
  c.final_ke_per_mgd /= std::max(granules, 1);
  return c;
}

std::string describe(const Checked& c) {
  std::ostringstream os;
  os << (c.collapsed   ? "CollapseError"
         : c.timed_out ? "TIMED OUT"
                       : "completed")
     << " at t = " << c.t_end_s << " s after " << c.wall_s << " s wall, " << c.events << " events ("
     << c.events_per_disk_per_period << " per disk per period, at most "
     << c.max_events_per_disk_per_ms << " per disk per ms), max overlap " << c.worst.max_overlap_m
     << " m, floor " << c.worst.max_floor_penetration_m << " m, ceiling "
     << c.worst.max_ceiling_penetration_m << " m, walls " << c.worst.max_wall_penetration_m
     << " m, energy error " << c.worst_energy_error_rel << " of the scale; at the end mean y "
     << c.final_mean_y_d0 << " d0, top " << c.final_max_top_d0 << " d0, KE/granule "
     << c.final_ke_per_mgd << " m0 g d0; mean y over the second half " << c.late_mean_y_d0 << " d0";
  if (c.collapsed) os << "; " << c.message.substr(0, 160);
  return os.str();
}

/// The invariants that hold whether or not the run collapsed.
void expect_invariants(const Scene& s, const Checked& c, const std::string& what) {
  const double d0 = s.granule_diameter_m;
  EXPECT_FALSE(c.timed_out) << what << ": " << describe(c);
  EXPECT_TRUE(c.worst.finite) << what << ": " << describe(c);
  EXPECT_LE(c.worst.max_overlap_m, kOverlapD0 * d0) << what << ": " << describe(c);
  EXPECT_LE(c.worst.max_floor_penetration_m, s.floor_tolerance_m + kOverlapD0 * d0)
      << what << ": " << describe(c);
  EXPECT_LE(c.worst.max_ceiling_penetration_m, kOverlapD0 * d0) << what << ": " << describe(c);
  EXPECT_LE(c.worst.max_wall_penetration_m, kOverlapD0 * d0) << what << ": " << describe(c);
  EXPECT_LE(c.worst_energy_error_rel, 1e-9) << what << ": " << describe(c);
  if (c.collapsed) {
    EXPECT_NE(c.message.find("Zeno"), std::string::npos) << what << ": " << c.message;
    EXPECT_NE(c.message.find("collapse model"), std::string::npos) << what << ": " << c.message;
  }
}

/// A run that must end: invariants, no collapse, bounded events per disk and period. Returns
/// what happened, for the caller's physical checks.
Checked expect_runs_through(const Scene& s, double duration_s, int checks, const std::string& what,
                            double max_rate = kMaxEventsPerDiskPerMs) {
  const Checked c = run_checked(s, duration_s, checks);
  std::printf("[ extreme  ] %s: %s\n", what.c_str(), describe(c).c_str());
  expect_invariants(s, c, what);
  EXPECT_FALSE(c.collapsed) << what << ": " << describe(c);
  if (!c.collapsed && !c.timed_out) {
    EXPECT_DOUBLE_EQ(c.t_end_s, duration_s) << what;
    EXPECT_LE(c.max_events_per_disk_per_ms, max_rate) << what << ": " << describe(c);
  }
  return c;
}

// --- vibration ------------------------------------------------------------------------------

// Gamma = 0: the floor stands still and the bed comes to rest on it (t > 0.12 s). A resting
// bed is the worst case of an event-driven engine: with the TC model every contact of the
// stack re-collides about every t_c. The run must have a bounded event rate or stop cleanly.
// With the default remedy the resting main bed (N = 180, 12 layers) settles at about 1200
// events per disk per ms of simulated time, 2e8 per simulated second, sustained: one
// simulated second would take minutes of wall time. The watchdog's default (500 per disk per
// ms; it was 2000, which let this run crawl on) stops it with a clean report. The minimum
// rebound speed carries the resting bed at a bounded rate, and the bed must then be at rest:
// a pile (180 granules, 30 d0 wide: 6 layers) whose kinetic energy is that of the 1e-2 m/s
// rebounds, far below m0 g d0.
TEST(ExtremesVibration, GammaZeroWithMinimumReboundComesToRest) {
  Scene s = bed();
  s.gamma = 0.0;
  s.v_rebound_mps = 1e-2;
  const Checked c = expect_runs_through(s, 0.5, 100, "Gamma = 0, N = 180, v_rebound = 1e-2");
  EXPECT_LT(c.final_ke_per_mgd, 0.01) << describe(c);
  EXPECT_LT(c.final_max_top_d0, 7.5) << describe(c);
  EXPECT_LT(c.final_mean_y_d0, 4.0) << describe(c);
}

TEST(ExtremesVibration, GammaTwentyThrowsTheBedAtTheCeiling) {
  Scene s = bed();
  s.gamma = 20.0;  // A = 33 d0, floor speed 3.1 m/s: granules reach the ceiling at 200 d0
  const Checked c = expect_runs_through(s, 0.5, 100, "Gamma = 20");
  EXPECT_GT(c.ceiling_events, 0u) << describe(c);
}

TEST(ExtremesVibration, OneHertz) {
  Scene s = bed();
  s.frequency_hz = 1.0;  // A = 596 d0 at Gamma = 3.6
  s.ceiling_d0 = 3000;   // the default 200 d0 is below the floor's top: refused (next test)
  expect_runs_through(s, 1.0, 100, "f = 1 Hz, one period");
}

TEST(ExtremesVibration, OneHertzNeedsAHigherCeiling) {
  Scene s = bed();
  s.frequency_hz = 1.0;
  try {
    validate(s);
    FAIL() << "f = 1 Hz with the default ceiling was accepted";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "container.ceiling_d0") << e.what();
  }
}

// f = 500 Hz: A = 0.0024 d0, the floor barely moves and the bed is a dense pile on a
// fast-shaking floor (the minimum rebound carries it, as at Gamma = 0): it settles like the
// resting bed.
TEST(ExtremesVibration, FiveHundredHertz) {
  Scene s = bed();
  s.frequency_hz = 500.0;
  s.v_rebound_mps = 1e-2;
  const Checked c = expect_runs_through(s, 0.3, 60, "f = 500 Hz, 150 periods, v_rebound = 1e-2");
  EXPECT_LT(c.final_max_top_d0, 7.5) << describe(c);
  EXPECT_LT(c.final_mean_y_d0, 4.0) << describe(c);
}

// A run of 1000 periods (100 s at 10 Hz) of a small bed: no drift in the bookkeeping, the
// floor phase or the periodic images.
TEST(ExtremesVibration, ThousandPeriods) {
  Scene s = bed();
  s.num_granules = 30;
  s.width_d0 = 10;
  expect_runs_through(s, 100.0, 200, "1000 periods, N = 30, W = 10 d0");
}

// --- intruder -------------------------------------------------------------------------------

Scene with_intruder(double diameter_ratio, double mass_ratio) {
  Scene s = bed();
  s.intruders.assign(1, IntruderSpec{});
  s.intruders.at(0).diameter_ratio = diameter_ratio;
  s.intruders.at(0).mass_ratio = mass_ratio;
  s.intruders.at(0).insert_time_s = 0.3;
  return s;
}

TEST(ExtremesIntruder, MassRatios) {
  for (double m : {1e-3, 1e4}) {
    // TC alone lets a 1e4 m0 intruder press the bed into a Zeno cascade (t = 0.73 s); the
    // minimum rebound of the default carries it.
    Scene s = with_intruder(7.0, m);
    s.v_rebound_mps = 1e-2;
    expect_runs_through(s, 0.8, 80,
                        "d_I = 7 d0, m_I/m0 = " + std::to_string(m) + ", v_rebound 1e-2");
  }
}

TEST(ExtremesIntruder, DiameterRatiosInTheW30Box) {
  for (double d : {0.1, 29.0}) {  // 29 = W - d0, the widest a periodic W = 30 d0 box allows
    const Scene s = with_intruder(d, 1.0);
    const Checked c = run_checked(s, 0.8, 80);
    const std::string what = "m_I = m0, d_I/d0 = " + std::to_string(d);
    std::printf("[ extreme  ] %s: %s\n", what.c_str(), describe(c).c_str());
    expect_invariants(s, c, what);
    EXPECT_FALSE(c.collapsed) << what << ": " << describe(c);
    EXPECT_TRUE(c.intruder_inserted) << what;
  }
}

TEST(ExtremesIntruder, TooWideIsRefused) {
  // Periodic W = 30 d0: d_I <= W - d0.
  Scene s = with_intruder(29.5, 1.0);
  try {
    validate(s);
    FAIL() << "d_I = 29.5 d0 accepted in a periodic 30 d0 box";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "intruders.0.diameter_ratio") << e.what();
  }
  Scene no_intruder = bed();
  Engine e(no_intruder);
  EXPECT_FALSE(e.request_intruder(29.5, 1.0, 40.0, 0.1).accepted);
  EXPECT_FALSE(e.request_intruder(7.0, 0.0, 40.0, 0.1).accepted);
  EXPECT_FALSE(e.request_intruder(7.0, -1.0, 40.0, 0.1).accepted);
  EXPECT_FALSE(e.request_intruder(std::nan(""), 1.0, 40.0, 0.1).accepted);
  EXPECT_FALSE(e.request_intruder(7.0, 1.0, 1.0, 0.1).accepted);  // reaches the floor's range
  EXPECT_TRUE(e.request_intruder(29.0, 1.0, 40.0, 0.1).accepted);
  // Side walls: d_I < W.
  Scene walls = bed();
  walls.periodic_x = false;
  Engine w(walls);
  EXPECT_FALSE(w.request_intruder(30.0, 1.0, 40.0, 0.1).accepted);
  EXPECT_TRUE(w.request_intruder(29.9, 1.0, 40.0, 0.1).accepted);
}

// --- contacts -------------------------------------------------------------------------------

// e0 = 0: elastic, the floor pumps energy in and nothing takes it out; e0 = 1: e = 1 - v^0.2,
// strongly dissipative (e = 0.37 at 0.1 m/s; TC alone lets it collapse onto the floor, so the
// minimum rebound carries it). The elastic bed must stand far higher (time average over the
// second half of the run).
TEST(ExtremesContact, RestitutionSlopeZeroAndOne) {
  Scene elastic = bed();
  elastic.granule_granule.e0 = elastic.granule_wall.e0 = 0.0;
  const Checked c0 = expect_runs_through(elastic, 1.0, 100, "e0 = 0");
  Scene lossy = bed();
  lossy.granule_granule.e0 = lossy.granule_wall.e0 = 1.0;
  lossy.v_rebound_mps = 1e-2;
  const Checked c1 = expect_runs_through(lossy, 1.0, 100, "e0 = 1, v_rebound = 1e-2");
  EXPECT_GT(c0.late_mean_y_d0, 2.0 * c1.late_mean_y_d0) << describe(c0) << "; " << describe(c1);
}

// Constant restitution with e0 = 1 is e = 0: perfectly inelastic, the textbook collapse
// (carried by the minimum rebound). (Its mean height over the second half, 10.2 d0, is that of
// the paper's contacts with the same remedy, 10.2 d0: the floor's throws set it.)
TEST(ExtremesContact, PerfectlyInelasticConstantRestitution) {
  Scene s = bed();
  s.restitution = RestitutionModel::Constant;
  s.granule_granule.e0 = s.granule_wall.e0 = 1.0;
  s.v_rebound_mps = 1e-2;
  expect_runs_through(s, 0.5, 50, "constant restitution, e = 0, v_rebound = 1e-2");
}

TEST(ExtremesContact, FrictionZeroAndTen) {
  for (double mu : {0.0, limits::kMu.hi}) {  // 10: the carried maximum (limits::kMu, issue 9)
    Scene s = bed();
    s.granule_granule.mu = s.granule_wall.mu = mu;
    expect_runs_through(s, 1.0, 100, "mu = " + std::to_string(mu));
  }
}

// --- collapse knobs -------------------------------------------------------------------------

TEST(ExtremesCollapse, VCritZeroIsHandled) {
  {
    Scene s = bed();
    s.v_crit_mps = 0.0;  // TC model alone
    expect_runs_through(s, 1.0, 100, "v_crit = 0, TC");
  }
}

TEST(ExtremesCollapse, VCritOneCentimetrePerSecond) {
  for (CollapseModel m : {CollapseModel::TC, CollapseModel::VCrit}) {
    Scene s = bed();
    s.collapse = m;
    s.v_crit_mps = 1e-2;
    expect_runs_through(
        s, 1.0, 100,
        std::string("v_crit = 1e-2, model ") + (m == CollapseModel::TC ? "tc" : "vcrit"));
  }
}

TEST(ExtremesCollapse, NegativeKnobsAreRefused) {
  struct Case {
    const char* key;
    void (*set)(Scene&);
  };
  const Case cases[] = {
      {"collapse.v_crit_mps", [](Scene& s) { s.v_crit_mps = -1e-6; }},
      {"collapse.tc_s", [](Scene& s) { s.tc_s = 0.0; }},
      {"collapse.tc_s", [](Scene& s) { s.tc_s = -1e-5; }},
      {"numerics.floor_tolerance_m", [](Scene& s) { s.floor_tolerance_m = 0.0; }},
      {"numerics.max_events_per_disk_per_ms", [](Scene& s) { s.max_events_per_disk_per_ms = 0; }},
      {"vibration.gamma", [](Scene& s) { s.gamma = -0.1; }},
      {"vibration.frequency_hz", [](Scene& s) { s.frequency_hz = 0.0; }},
      {"contact.granule_granule.mu", [](Scene& s) { s.granule_granule.mu = -1.0; }},
  };
  for (const Case& c : cases) {
    Scene s = bed();
    c.set(s);
    try {
      validate(s);
      ADD_FAILURE() << c.key << ": accepted";
    } catch (const SceneError& e) {
      EXPECT_EQ(e.key(), c.key) << e.what();
    }
    EXPECT_THROW(Engine{s}, SceneError) << c.key;
  }
}

// --- dense beds -----------------------------------------------------------------------------

// Lattice spacing 1.01 d0: every granule starts 0.01 d0 from its neighbours (carried by the
// minimum rebound). The vibrated floor fluidises it: the bed ends above its initial lattice
// (top 10.1 d0 above the floor's top).
TEST(ExtremesDense, DenselyPackedBed) {
  Scene s = bed();
  s.lattice_spacing_d0 = 1.01;
  s.num_granules = 290;  // 29 columns x 10 rows
  s.v_rebound_mps = 1e-2;
  const Checked c = expect_runs_through(s, 0.4, 80, "spacing 1.01 d0, N = 290, v_rebound = 1e-2");
  EXPECT_GT(c.final_max_top_d0, 12.0) << describe(c);
}

// --- property: random valid scenes ----------------------------------------------------------

/// A random valid scene from the generator's integers (so that rapidcheck can shrink them).
struct RandomScene {
  int n = 10, width_d0 = 10, periodic = 1, f_centi_log = 0, gamma_centi = 360, e0_centi = 40,
      mu_centi = 20, constant = 0, collapse_tc = 1, intruder = 0, d_deci = 10, m_log_deci = 0,
      rebound = 0;

  Scene scene() const {
    Scene s = bed();
    s.num_granules = n;
    s.width_d0 = width_d0;
    s.periodic_x = periodic != 0;
    s.frequency_hz = 5.0 * std::pow(10.0, f_centi_log / 100.0);  // 5 .. 100 Hz
    s.gamma = gamma_centi / 100.0;
    s.restitution = constant ? RestitutionModel::Constant : RestitutionModel::VelocityDependent;
    s.granule_granule.e0 = s.granule_wall.e0 = e0_centi / 100.0;
    s.granule_granule.mu = s.granule_wall.mu = mu_centi / 100.0;
    s.collapse = collapse_tc ? CollapseModel::TC : CollapseModel::VCrit;
    s.v_rebound_mps = rebound ? 1e-2 : 0.0;
    s.max_events_per_disk_per_ms = 20000;
    // Room for the lattice (first row at A + d0) and, above it, the intruder.
    const double a_d0 = s.amplitude_m() / s.granule_diameter_m;
    const double cols = std::floor(s.width_d0 / s.lattice_spacing_d0);
    const double rows = std::ceil(n / cols);
    const double lattice_top = a_d0 + 1.0 + (rows - 1.0) * s.lattice_spacing_d0 + 0.5;
    if (intruder) {
      const double max_d = s.periodic_x ? s.width_d0 - 1.0 : s.width_d0 - 0.01;
      s.intruders.assign(1, IntruderSpec{});
      s.intruders.at(0).diameter_ratio = std::min(d_deci / 10.0, max_d);
      s.intruders.at(0).mass_ratio = std::pow(10.0, m_log_deci / 10.0);
      s.intruders.at(0).insert_time_s = 0.1;
      s.intruders.at(0).height_d0 = lattice_top + 2.0 + 0.5 * s.intruders.at(0).diameter_ratio;
    }
    const double d_i =
        s.intruders.empty() ? IntruderSpec{}.diameter_ratio : s.intruders[0].diameter_ratio;
    s.ceiling_d0 = std::max(200.0, lattice_top + 2.0 * (d_i + 10.0));
    return s;
  }
  std::string text() const {
    const Scene s = scene();
    std::ostringstream os;
    os << "N = " << s.num_granules << ", W = " << s.width_d0 << " d0, "
       << (s.periodic_x ? "periodic" : "walls") << ", f = " << s.frequency_hz
       << " Hz, Gamma = " << s.gamma << ", e0 = " << s.granule_granule.e0
       << (constant ? " (constant)" : "") << ", mu = " << s.granule_granule.mu << ", "
       << (collapse_tc ? "tc" : "vcrit") << (rebound ? ", v_rebound = 1e-2" : "");
    if (intruder)
      os << ", intruder d = " << s.intruders.at(0).diameter_ratio
         << " m = " << s.intruders.at(0).mass_ratio;
    return os.str();
  }
};

/// The property: a valid scene runs 0.3 s with the invariants holding, or collapses cleanly.
/// Returns an empty string when it holds, else what failed.
std::string property_fails(const RandomScene& r, bool* collapsed = nullptr) {
  const Scene s = r.scene();
  try {
    validate(s);
  } catch (const SceneError& e) {
    return "generator produced an invalid scene (" + r.text() + "): " + e.what();
  }
  const Checked c = run_checked(s, 0.3, 30, 20.0);
  if (collapsed) *collapsed = c.collapsed;
  const double d0 = s.granule_diameter_m;
  std::string bad;
  if (c.timed_out) bad += " timed out;";
  if (!c.worst.finite) bad += " non-finite state;";
  if (c.worst.max_overlap_m > kOverlapD0 * d0) bad += " overlap;";
  if (c.worst.max_floor_penetration_m > s.floor_tolerance_m + kOverlapD0 * d0) bad += " floor;";
  if (c.worst.max_ceiling_penetration_m > kOverlapD0 * d0) bad += " ceiling;";
  if (c.worst.max_wall_penetration_m > kOverlapD0 * d0) bad += " walls;";
  if (c.worst_energy_error_rel > 1e-9) bad += " energy balance;";
  if (c.collapsed && c.message.find("Zeno") == std::string::npos) bad += " unclear collapse;";
  if (!c.collapsed && !c.timed_out && c.max_events_per_disk_per_ms > kMaxEventsPerDiskPerMs)
    bad += " event rate;";
  return bad.empty() ? std::string() : r.text() + ":" + bad + " " + describe(c);
}

#ifdef VIBROBED_HAVE_RAPIDCHECK
TEST(ExtremesProperty, RandomValidScenesKeepTheInvariantsOrCollapseCleanly) {
  rc::detail::TestParams params;
  params.seed = 20261213;  // fixed: the same scenes on every run
  params.maxSuccess = 24;
  params.maxSize = 100;
  rc::detail::TestMetadata meta;
  meta.id = "ExtremesProperty/RandomValidScenes";
  meta.description = "random valid scenes keep the invariants or collapse cleanly";
  int collapsed = 0, runs = 0;
  const auto result = rc::detail::checkTestable(
      [&]() {
        RandomScene r;
        r.n = *rc::gen::inRange(1, 201);
        r.width_d0 = *rc::gen::inRange(3, 61);
        r.periodic = *rc::gen::inRange(0, 2);
        r.f_centi_log = *rc::gen::inRange(0, 131);  // 5 .. 100 Hz
        r.gamma_centi = *rc::gen::inRange(0, 801);
        r.e0_centi = *rc::gen::inRange(0, 101);
        r.mu_centi = *rc::gen::inRange(0, 201);
        r.constant = *rc::gen::inRange(0, 2);
        r.collapse_tc = *rc::gen::inRange(0, 4) > 0 ? 1 : 0;  // mostly the default model
        r.intruder = *rc::gen::inRange(0, 2);
        r.d_deci = *rc::gen::inRange(1, 151);       // 0.1 .. 15 d0
        r.m_log_deci = *rc::gen::inRange(-20, 21);  // 0.01 .. 100 m0
        r.rebound = *rc::gen::inRange(0, 2);
        bool fell = false;
        const std::string bad = property_fails(r, &fell);
        ++runs;
        if (fell) ++collapsed;
        RC_ASSERT(bad == std::string());
      },
      meta, params);
  std::ostringstream os;
  rc::detail::printResultMessage(result, os);
  EXPECT_TRUE(result.template is<rc::detail::SuccessResult>()) << os.str();
  std::printf("[ property ] %d scenes run (%d collapsed cleanly)\n", runs, collapsed);
}
#else
TEST(ExtremesProperty, RandomValidScenesKeepTheInvariantsOrCollapseCleanly) {
  // Without rapidcheck: the same property over scenes drawn from a seeded generator.
  test::Rng rng(20261213);
  for (int k = 0; k < 24; ++k) {
    RandomScene r;
    r.n = rng.integer(1, 200);
    r.width_d0 = rng.integer(3, 60);
    r.periodic = rng.integer(0, 1);
    r.f_centi_log = rng.integer(0, 130);
    r.gamma_centi = rng.integer(0, 800);
    r.e0_centi = rng.integer(0, 100);
    r.mu_centi = rng.integer(0, 200);
    r.constant = rng.integer(0, 1);
    r.collapse_tc = rng.integer(0, 3) > 0 ? 1 : 0;
    r.intruder = rng.integer(0, 1);
    r.d_deci = rng.integer(1, 150);
    r.m_log_deci = rng.integer(-20, 20);
    r.rebound = rng.integer(0, 1);
    EXPECT_EQ(property_fails(r), "") << "case " << k;
  }
}
#endif

// --- convergence ----------------------------------------------------------------------------

/// Granular temperature of the main bed: (var vx + var vy) / 2 about the mean velocity of
/// each (1 d0 height bin, 1/20 of the floor period) class, pooled over the bins, from 0.6 s to
/// the end, one snapshot per ms. Returns the bed's mean T [m^2/s^2], NaN after a collapse.
double bed_temperature(const Scene& s, double end_s) {
  constexpr int kPhases = 20, kBins = 80, kBinMin = -8;
  std::vector<double> n(kBins * kPhases), sx(n), sy(n), sxx(n), syy(n);
  try {
    Engine e(s);
    e.advance_to(0.6);
    for (double t = 0.6; t <= end_s + 1e-12; t += 1e-3) {
      e.advance_to(t);
      const int ph =
          std::min(kPhases - 1, static_cast<int>(std::fmod(t * s.frequency_hz, 1.0) * kPhases));
      for (const DiskState& d : e.snapshot()) {
        const int b =
            static_cast<int>(std::floor(d.position_m.y() / s.granule_diameter_m)) - kBinMin;
        if (b < 0 || b >= kBins) continue;
        const auto i = static_cast<std::size_t>(b * kPhases + ph);
        n[i] += 1;
        sx[i] += d.velocity_mps.x();
        sy[i] += d.velocity_mps.y();
        sxx[i] += d.velocity_mps.x() * d.velocity_mps.x();
        syy[i] += d.velocity_mps.y() * d.velocity_mps.y();
      }
    }
  } catch (const CollapseError&) {
    return std::nan("");
  }
  double ss = 0.0, dof = 0.0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (n[i] < 2) continue;
    ss += sxx[i] - sx[i] * sx[i] / n[i] + syy[i] - sy[i] * sy[i] / n[i];
    dof += n[i] - 1;
  }
  return 0.5 * ss / dof;
}

struct SeedStats {
  double mean = 0.0, se = 0.0;
  int n = 0;
};
SeedStats seed_stats(const std::vector<double>& v) {
  SeedStats s;
  double sum = 0.0, sum2 = 0.0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    sum += x;
    sum2 += x * x;
    ++s.n;
  }
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  if (s.n > 1) s.se = std::sqrt(std::max(0.0, (sum2 - s.n * s.mean * s.mean) / (s.n - 1)) / s.n);
  return s;
}

// Halving the floor tolerance, and halving t_c, of the `accurate` preset changes the bed's
// temperature by less than its seed-to-seed error (3 standard errors of the difference). The
// full study with profiles, lambda and D is `vibrobed tradeoff` (docs/tradeoff.md); it also
// shows that the engine default t_c = 1e-5 s is NOT converged (the bed is about 5 % hotter).
TEST(ExtremesConvergence, HalvingToleranceAndTcChangesTemperatureWithinItsError) {
  // Seed 1 falls into a Zeno cascade at the first landing with t_c / 2 = 1.5e-6 s (smaller
  // t_c: rarer remedy); the study counts such runs. Seeds 2-6 run with all three settings.
  const std::vector<std::uint64_t> seeds = {2, 3, 4, 5, 6};
  Scene base = bed();
  apply_preset(base, "accurate");
  auto temperatures = [&](double tolerance, double tc) {
    std::vector<double> t;
    for (std::uint64_t seed : seeds) {
      Scene s = base;
      s.seed = seed;
      s.floor_tolerance_m = tolerance;
      s.tc_s = tc;
      t.push_back(bed_temperature(s, 1.6));
    }
    return seed_stats(t);
  };
  const SeedStats ref = temperatures(base.floor_tolerance_m, base.tc_s);
  ASSERT_EQ(ref.n, static_cast<int>(seeds.size()));
  ASSERT_GT(ref.se, 0.0);
  const SeedStats tol = temperatures(0.5 * base.floor_tolerance_m, base.tc_s);
  const SeedStats tc = temperatures(base.floor_tolerance_m, 0.5 * base.tc_s);
  std::printf(
      "[ converge ] T = %.5g +- %.2g (accurate), %.5g +- %.2g (tolerance / 2), "
      "%.5g +- %.2g (t_c / 2) m^2/s^2; %d and %d of %zu seeds ran\n",
      ref.mean, ref.se, tol.mean, tol.se, tc.mean, tc.se, tol.n, tc.n, seeds.size());
  ASSERT_EQ(tol.n, static_cast<int>(seeds.size()));
  ASSERT_EQ(tc.n, static_cast<int>(seeds.size()));
  EXPECT_LE(std::abs(tol.mean - ref.mean), 3.0 * std::hypot(ref.se, tol.se));
  EXPECT_LE(std::abs(tc.mean - ref.mean), 3.0 * std::hypot(ref.se, tc.se));
}

// A bed with more than 2 MiB of disk records prefetches neighbours (engine.cpp): the only
// scenes that run that code. Through the landing, periodic and between side walls, nothing
// overlaps or crosses a boundary and the energy books balance. (The sanitizer run,
// scripts/sanitize.sh, runs this test too: the prefetches stay inside their arrays.)
TEST(ExtremesLargeBed, PrefetchingBedsLandCleanly) {
  for (const bool periodic : {true, false}) {
    Scene s;
    s.intruders.clear();
    s.num_granules = 12000;
    s.width_d0 = 2000.0;
    s.periodic_x = periodic;
    Engine e(s);
    const double d0 = s.granule_diameter_m;
    Geometry worst;
    for (const double t : {0.06, 0.1}) {  // the lattice lands at about 0.05 s
      e.advance_to(t);
      worst.merge(check_geometry(e));
    }
    EXPECT_GT(e.stats().events.pair, 50000u) << (periodic ? "periodic" : "walls");
    EXPECT_TRUE(worst.finite);
    EXPECT_LE(worst.max_overlap_m, 1e-9 * d0) << (periodic ? "periodic" : "walls");
    EXPECT_LE(worst.max_floor_penetration_m, 1e-9 * d0);
    EXPECT_LE(worst.max_wall_penetration_m, 1e-9 * d0);
    const double e_scale = e.kinetic_energy_J() + std::abs(e.potential_energy_J());
    EXPECT_LE(std::abs(e.energy_balance_error_J()), 1e-9 * e_scale);
  }
}

}  // namespace
}  // namespace vibrobed
