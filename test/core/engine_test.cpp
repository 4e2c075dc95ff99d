// The engine as a whole: an elastic hard-disk gas against conservation laws and Henderson's
// equation of state; the paper's main scene for geometric validity and energy bookkeeping;
// determinism; intruder insertion; vibration changes; the Zeno watchdog.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"

namespace vibrobed {
namespace {

using test::check_geometry;
using test::Geometry;

double wall_seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// --- elastic hard-disk gas ------------------------------------------------------------------

/// Elastic (e0 = 0), frictionless (mu = 0, beta0 = -1) disks in the periodic box between the
/// flat floor (Gamma = 0) and the ceiling, without (or with negligible) gravity.
Scene gas_scene(double gravity_mps2) {
  Scene s;
  s.name = "hard_disk_gas";
  s.gravity_mps2 = gravity_mps2;
  s.gamma = 0.0;
  s.width_d0 = 20;
  s.ceiling_d0 = 60;
  s.num_granules = 500;  // area fraction 500 (pi/4) / (20 * 60) = 0.327
  s.lattice_spacing_d0 = 1.25;
  s.initial_speed_mps = 0.1;
  s.seed = 7;
  s.granule_granule = {0.0, -1.0, 0.0};
  s.granule_wall = {0.0, -1.0, 0.0};
  s.collapse = CollapseModel::VCrit;
  s.v_crit_mps = 0.0;
  s.v_rebound_mps = 0.0;  // an elastic gas: the minimum rebound would add energy to slow impacts
  return s;
}

/// Henderson's equation of state for hard disks, Z = P / (n k T).
double henderson_z(double eta) {
  return (1.0 + eta * eta / 8.0) / ((1.0 - eta) * (1.0 - eta));
}

double momentum_x(const Engine& e, double* scale) {
  double p = 0.0;
  *scale = 0.0;
  for (const DiskState& d : e.snapshot()) {
    p += d.mass_kg * d.velocity_mps.x();
    *scale += d.mass_kg * d.velocity_mps.norm();
  }
  return p;
}

/// Runs the gas for 1,000,000 events and checks conservation, geometry and the pressure.
/// The pressure is the momentum the floor and the ceiling receive, sum 2 m |v_y| over wall
/// collisions, per unit length and time: each wall event is matched (through step() and the
/// event counters) to the disk touching that wall, moving away from it.
void run_gas(const Scene& scene) {
  Engine e(scene);
  const double d0 = scene.granule_diameter_m, a = 0.5 * d0;
  const double w = e.width_m(), h = e.ceiling_m();
  const double energy0 = e.kinetic_energy_J() + e.potential_energy_J();
  double px_scale = 0.0;
  const double px0 = momentum_x(e, &px_scale);
  const auto start = std::chrono::steady_clock::now();

  // Equilibrate: the lattice spreads to fill the box (a few sound crossings).
  constexpr std::uint64_t kTotalEvents = 1000000, kEquilibration = 200000;
  constexpr int kBlocks = 8;
  while (e.stats().events.total() < kEquilibration) ASSERT_TRUE(e.step());

  // The bulk density is measured away from the walls (layering there decays within a few d0).
  const double band_lo = 15 * d0, band_hi = h - 15 * d0;
  std::vector<double> ratio;
  Geometry worst;
  double max_gap_at_ceiling_event = 0.0, max_gap_at_floor_event = 0.0, max_spin = 0.0;
  for (int b = 0; b < kBlocks; ++b) {
    const std::uint64_t end = kEquilibration + (kTotalEvents - kEquilibration) * (b + 1) / kBlocks;
    const double t_begin = e.time();
    double impulse = 0.0, bulk = 0.0;
    int samples = 0;
    while (e.stats().events.total() < end) {
      const std::uint64_t ceiling = e.stats().events.ceiling, floor = e.stats().events.floor;
      ASSERT_TRUE(e.step());
      const bool at_ceiling = e.stats().events.ceiling != ceiling;
      const bool at_floor = e.stats().events.floor != floor;
      if (at_ceiling || at_floor) {
        double best = kInf, dp = 0.0;
        for (std::size_t i = 0; i < e.num_disks(); ++i) {
          const DiskState d = e.disk(i);
          const double gap =
              at_ceiling ? h - a - d.position_m.y() : d.position_m.y() - a - e.floor_y(e.time());
          const double away = at_ceiling ? -d.velocity_mps.y() : d.velocity_mps.y();
          if (away > 0.0 && std::abs(gap) < best) {
            best = std::abs(gap);
            dp = 2.0 * d.mass_kg * away;  // elastic reflection off a wall at rest
          }
        }
        double& worst_gap = at_ceiling ? max_gap_at_ceiling_event : max_gap_at_floor_event;
        worst_gap = std::max(worst_gap, best);
        impulse += dp;
      }
      const std::uint64_t n = e.stats().events.total();
      if (n % 500 == 0) {
        for (std::size_t i = 0; i < e.num_disks(); ++i) {
          const double y = e.disk(i).position_m.y();
          bulk += (y > band_lo && y < band_hi) ? 1.0 : 0.0;
        }
        ++samples;
      }
      if (n % 5000 == 0) {
        worst.merge(check_geometry(e));
        for (const DiskState& d : e.snapshot())
          max_spin = std::max(max_spin, std::abs(d.omega_radps));
      }
    }
    const double duration = e.time() - t_begin;
    ASSERT_GT(samples, 50);
    // Temperature from the kinetic energy, exactly conserved: 2N - 1 quadratic degrees of
    // freedom after removing the conserved x momentum of the centre of mass.
    double scale = 0.0;
    const double px = momentum_x(e, &scale);
    const double n_disks = static_cast<double>(e.num_disks());
    const double total_mass = scene.granule_mass_kg * n_disks;
    const double kt = (e.kinetic_energy_J() - px * px / (2.0 * total_mass)) / (n_disks - 0.5);
    const double pressure = impulse / (2.0 * w * duration);  // floor and ceiling together
    const double n_bulk = bulk / samples / (w * (band_hi - band_lo));
    const double eta = n_bulk * kPi * a * a;
    const double z = pressure / (n_bulk * kt);
    ratio.push_back(z / henderson_z(eta));
    std::printf("  gas block %d: %.3f s, eta_bulk = %.4f, Z = %.4f, Henderson %.4f\n", b, duration,
                eta, z, henderson_z(eta));
  }
  const double wall_s = wall_seconds_since(start);

  // Energy and x momentum: conserved to round-off over 10^6 events.
  const double energy1 = e.kinetic_energy_J() + e.potential_energy_J();
  double scale = 0.0;
  const double px1 = momentum_x(e, &scale);
  EXPECT_GE(e.stats().events.total(), kTotalEvents);
  EXPECT_LE(std::abs(energy1 - energy0), 1e-10 * energy0)
      << "relative " << (energy1 - energy0) / energy0;
  EXPECT_LE(std::abs(e.energy_balance_error_J()), 1e-10 * energy0);
  EXPECT_LE(std::abs(e.stats().energy_dissipated_J), 1e-10 * energy0);
  EXPECT_LE(std::abs(px1 - px0), 1e-10 * px_scale) << "px0 = " << px0 << ", px1 = " << px1;
  EXPECT_EQ(max_spin, 0.0) << "a frictionless gas must not spin";
  EXPECT_EQ(e.stats().restitution_clamps, 0u);
  // Geometry at 160 sampled instants.
  EXPECT_TRUE(worst.finite);
  EXPECT_LE(worst.max_overlap_m, 1e-9 * d0);
  EXPECT_LE(worst.max_floor_penetration_m, 1e-9 * d0);
  EXPECT_LE(worst.max_ceiling_penetration_m, 1e-9 * d0);
  // Each wall event is processed with its disk touching the wall: |gap| <= 1e-9 d0.
  EXPECT_LE(max_gap_at_ceiling_event, 1e-9 * d0) << "ceiling collision away from the ceiling";
  EXPECT_LE(max_gap_at_floor_event, 1e-9 * d0) << "floor collision away from the floor";

  // Pressure: Henderson within the block-to-block error (3 standard errors) plus 1 % for the
  // equation of state's own accuracy at this density and finite-size effects.
  const double blocks = static_cast<double>(ratio.size());
  double mean = 0.0;
  for (double r : ratio) mean += r / blocks;
  double var = 0.0;
  for (double r : ratio) var += (r - mean) * (r - mean) / (blocks - 1.0);
  const double se = std::sqrt(var / blocks);
  std::printf(
      "gas: %llu events in %.2f s wall (%.1f s simulated); Z / Z_Henderson = %.4f +- %.4f; "
      "energy drift %.2e, x momentum drift %.2e, max overlap %.2e d0, max floor penetration %.2e "
      "d0, "
      "max |gap| at ceiling / floor events %.2e / %.2e d0, %llu floor-root iterations\n",
      static_cast<unsigned long long>(e.stats().events.total()), wall_s, e.time(), mean, se,
      (energy1 - energy0) / energy0, (px1 - px0) / px_scale, worst.max_overlap_m / d0,
      worst.max_floor_penetration_m / d0, max_gap_at_ceiling_event / d0,
      max_gap_at_floor_event / d0,
      static_cast<unsigned long long>(e.stats().floor_root_iterations));
  EXPECT_GT(se, 0.0);
  EXPECT_LT(se, 0.02) << "blocks too noisy to test the equation of state";
  EXPECT_LE(std::abs(mean - 1.0), 3.0 * se + 0.01);
}

// Without gravity (gravity_mps2 = 0: the floor and the ceiling are flat static walls).
TEST(EngineGas, ElasticGasConservesEnergyMomentumAndMatchesHenderson) {
  const Scene s = gas_scene(0.0);
  ASSERT_NO_THROW(validate(s));
  run_gas(s);
}

// --- the paper's main scene -----------------------------------------------------------------

class MainScene : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(MainScene, TwoSecondsWithoutOverlapsAndWithExactEnergyBookkeeping) {
  Scene s;  // defaults: the paper's main experiment
  s.seed = GetParam();
  Engine e(s);
  const double d0 = s.granule_diameter_m;
  Geometry worst;
  double max_kinetic = e.kinetic_energy_J(), max_balance_error = 0.0;
  const auto start = std::chrono::steady_clock::now();
  constexpr int kSamples = 250;
  for (int k = 1; k <= kSamples; ++k) {
    ASSERT_NO_THROW(e.advance_to(2.0 * k / kSamples)) << "t = " << e.time();
    worst.merge(check_geometry(e));
    max_kinetic = std::max(max_kinetic, e.kinetic_energy_J());
    max_balance_error = std::max(max_balance_error, std::abs(e.energy_balance_error_J()));
  }
  const double wall_s = wall_seconds_since(start);
  const RunStats& st = e.stats();
  const double rate = static_cast<double>(st.events.total()) / e.time();
  std::printf(
      "main scene seed %llu: %.2f s wall, %.3g events/s simulated (pair %llu, floor %llu, cell "
      "%llu, "
      "other %llu, stale %llu), overlap repairs %llu, below-floor repairs %llu, tc %llu, vcrit "
      "%llu, "
      "lifts %llu; max overlap %.2e d0, max floor penetration %.2e d0, energy error %.2e of max "
      "KE\n",
      static_cast<unsigned long long>(s.seed), wall_s, rate,
      static_cast<unsigned long long>(st.events.pair),
      static_cast<unsigned long long>(st.events.floor),
      static_cast<unsigned long long>(st.events.cell_crossing),
      static_cast<unsigned long long>(st.events.other),
      static_cast<unsigned long long>(st.events.stale),
      static_cast<unsigned long long>(st.overlap_repairs),
      static_cast<unsigned long long>(st.below_floor_repairs),
      static_cast<unsigned long long>(st.tc_activations),
      static_cast<unsigned long long>(st.vcrit_activations),
      static_cast<unsigned long long>(st.floor_lifts), worst.max_overlap_m / d0,
      worst.max_floor_penetration_m / d0, max_balance_error / max_kinetic);
  EXPECT_EQ(e.time(), 2.0);
  EXPECT_TRUE(worst.finite);
  EXPECT_LE(worst.max_overlap_m, 1e-9 * d0);
  EXPECT_LE(worst.max_floor_penetration_m, 1e-9 * d0);
  EXPECT_LE(worst.max_ceiling_penetration_m, 0.0);
  EXPECT_LE(max_balance_error, 1e-9 * max_kinetic);
  EXPECT_TRUE(std::isfinite(e.kinetic_energy_J()));
  EXPECT_GT(st.energy_dissipated_J, 0.0);  // inelastic collisions lose energy...
  EXPECT_GT(st.energy_from_floor_J, 0.0);  // ...which the vibrated floor puts back
  // The separate implementation measured ~1e5 events per simulated second in steady state.
  EXPECT_GT(rate, 3e4);
  EXPECT_LT(rate, 1e6);
  EXPECT_GT(st.events.pair, st.events.floor);
  // The bed stays a bed: every disk is in the box and most are low.
  int low = 0;
  for (const DiskState& d : e.snapshot()) low += d.position_m.y() < 40 * d0;
  EXPECT_GT(low, 150);
}

// Seeds 4 and 6 fall into a Zeno cascade with the v_crit rule alone; with the default collapse
// model they must run through.
INSTANTIATE_TEST_SUITE_P(Seeds, MainScene, ::testing::Values(1u, 2u, 3u, 4u, 6u));

// --- determinism ----------------------------------------------------------------------------

TEST(EngineDeterminism, SameSeedSameHashDifferentSeedDifferentHash) {
  Scene s;
  s.seed = 5;
  Engine a(s), b(s);
  const std::uint64_t h0 = a.state_hash();
  EXPECT_EQ(h0, b.state_hash());
  a.advance_to(1.0);
  b.advance_to(1.0);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  EXPECT_NE(a.state_hash(), h0);
  EXPECT_EQ(a.stats().events.total(), b.stats().events.total());
  const std::vector<DiskState> sa = a.snapshot(), sb = b.snapshot();
  for (std::size_t i = 0; i < sa.size(); ++i) {
    ASSERT_EQ(sa[i].position_m, sb[i].position_m) << i;
    ASSERT_EQ(sa[i].velocity_mps, sb[i].velocity_mps) << i;
  }
  Scene other = s;
  other.seed = 6;
  Engine c(other);
  EXPECT_NE(c.state_hash(), h0);
  c.advance_to(1.0);
  EXPECT_NE(c.state_hash(), a.state_hash());
}

TEST(EngineDeterminism, AdvancingInSmallStepsGivesTheSameTrajectory) {
  // The node advances in wall-clock-sized chunks; the trajectory must not depend on them.
  Scene s;
  s.seed = 2;
  Engine whole(s), chunks(s);
  whole.advance_to(0.5);
  for (int k = 1; k <= 500; ++k) chunks.advance_to(0.5 * k / 500);
  EXPECT_EQ(whole.state_hash(), chunks.state_hash());
  EXPECT_EQ(whole.stats().events.total(), chunks.stats().events.total());
}

// --- intruder -------------------------------------------------------------------------------

TEST(EngineIntruder, ReplacesOneGranuleAtRestAndNeverOverlaps) {
  Scene s;
  s.seed = 3;
  Engine e(s);
  const double d0 = s.granule_diameter_m;
  e.advance_to(0.2);
  const IntruderRequest r = e.request_intruder(15, 8, 40, 0.3);
  ASSERT_TRUE(r.accepted) << r.message;
  EXPECT_TRUE(e.intruder_pending());
  EXPECT_FALSE(e.intruder_index().has_value());
  while (!e.intruder_index() && e.time() < 1.0) ASSERT_TRUE(e.step());
  ASSERT_TRUE(e.intruder_index().has_value());
  EXPECT_FALSE(e.intruder_pending());
  EXPECT_GE(e.intruder_inserted_at_s(), 0.3);
  EXPECT_EQ(e.intruder_inserted_at_s(), e.time());
  std::printf("intruder inserted at t = %.6f s\n", e.intruder_inserted_at_s());
  const std::size_t idx = *e.intruder_index();
  const DiskState in = e.disk(idx);
  EXPECT_TRUE(in.intruder);
  EXPECT_EQ(in.position_m, Vec2(0.5 * e.width_m(), 40 * d0));
  EXPECT_EQ(in.velocity_mps, Vec2(0, 0));
  EXPECT_EQ(in.omega_radps, 0.0);
  EXPECT_DOUBLE_EQ(in.radius_m, 7.5 * d0);
  EXPECT_DOUBLE_EQ(in.mass_kg, 8 * s.granule_mass_kg);
  EXPECT_DOUBLE_EQ(in.inertia_kgm2, s.inertia_factor * in.mass_kg * in.radius_m * in.radius_m);
  // Counted: one granule replaced, so the number of disks is unchanged and one is the intruder.
  EXPECT_EQ(e.num_disks(), static_cast<std::size_t>(s.num_granules));
  int intruders = 0;
  for (const DiskState& d : e.snapshot()) intruders += d.intruder;
  EXPECT_EQ(intruders, 1);
  EXPECT_LE(check_geometry(e).max_overlap_m, 0.0) << "intruder created overlapping";
  // It falls freely at first, then lands in the bed; nothing ever overlaps it.
  e.advance_to(e.time() + 0.01);
  EXPECT_NEAR(e.disk(idx).velocity_mps.y(), -s.gravity_mps2 * 0.01, 1e-9);
  Geometry worst;
  for (int k = 1; k <= 100; ++k) {
    e.advance_to(0.3 + 0.01 * k);
    const Geometry g = check_geometry(e);
    worst.max_overlap_m = std::max(worst.max_overlap_m, g.max_overlap_m);
    worst.max_floor_penetration_m =
        std::max(worst.max_floor_penetration_m, g.max_floor_penetration_m);
    worst.finite = worst.finite && g.finite;
  }
  EXPECT_TRUE(worst.finite);
  EXPECT_LE(worst.max_overlap_m, 1e-9 * d0);
  EXPECT_LE(worst.max_floor_penetration_m, 1e-9 * d0);
  EXPECT_LE(std::abs(e.energy_balance_error_J()),
            1e-9 * (e.kinetic_energy_J() + std::abs(e.potential_energy_J())));
  EXPECT_LT(e.disk(idx).position_m.y(), 40 * d0);  // it has come down
}

TEST(EngineIntruder, SceneIntruderIsScheduledAtConstruction) {
  Scene s;
  s.intruders.assign(1, IntruderSpec{});
  s.intruders.at(0).insert_time_s = 0.25;
  s.intruders.at(0).diameter_ratio = 5;
  Engine e(s);
  EXPECT_TRUE(e.intruder_pending());
  e.advance_to(0.3);
  ASSERT_TRUE(e.intruder_index().has_value());
  EXPECT_GE(e.intruder_inserted_at_s(), 0.25);
  EXPECT_DOUBLE_EQ(e.disk(*e.intruder_index()).radius_m, 2.5 * s.granule_diameter_m);
}

TEST(EngineIntruder, RefusesRequestsThatCannotFit) {
  Scene s;
  Engine e(s);
  const double nan = std::nan("");
  struct Bad {
    double d, m, h, t;
    const char* why;
  };
  const Bad bad[] = {
      {30, 1, 40, 0.3, "wider than the box"},
      {29.5, 1, 40, 0.3, "touches its own periodic image"},
      {nan, 1, 40, 0.3, "NaN diameter"},
      {15, nan, 40, 0.3, "NaN mass"},
      {15, 1, nan, 0.3, "NaN height"},
      {15, 1, 40, nan, "NaN time"},
      {kInf, 1, 40, 0.3, "infinite diameter"},
      {15, 1, 40, kInf, "infinite time"},
      {-3, 1, 40, 0.3, "negative diameter"},
      {15, 0, 40, 0.3, "zero mass"},
      {15, 1, 5, 0.3, "reaches into the floor's range"},
      {15, 1, 195, 0.3, "reaches the ceiling"},
  };
  for (const Bad& b : bad) {
    const IntruderRequest r = e.request_intruder(b.d, b.m, b.h, b.t);
    EXPECT_FALSE(r.accepted) << b.why;
    EXPECT_FALSE(r.message.empty()) << b.why;
    EXPECT_FALSE(e.intruder_pending()) << b.why;
  }
}

// The node checks ~insert_intruder with validate_intruder; the engine must then accept what it
// accepts, and refuse what it refuses.
TEST(EngineIntruder, RequestAgreesWithValidateIntruder) {
  Scene s;
  for (double d : {1.0, 15.0, 23.0, 28.5, 28.999, 29.0, 29.001, 29.5}) {
    for (double h : {40.0, d / 2 + 0.5}) {
      Engine e(s);
      IntruderSpec spec;
      spec.diameter_ratio = d;
      spec.height_d0 = h;
      bool valid = true;
      try {
        validate_intruder(s, spec);
      } catch (const SceneError&) {
        valid = false;
      }
      const IntruderRequest r = e.request_intruder(d, 1, h, 0.1);
      EXPECT_EQ(r.accepted, valid) << "d_I = " << d << " d0, height " << h << " d0: " << r.message;
    }
  }
}

// --- vibration changes ----------------------------------------------------------------------

/// Frequency [Hz] and amplitude [m] of the floor motion measured from floor_y samples over
/// [t0, t0 + periods / f_guess]: mean-level upward crossings (linear interpolation) and the
/// sampled extremes.
void measure_floor(const Engine& e, double t0, double f_guess, int periods, double* f,
                   double* amplitude) {
  const int per_period = 4000;
  const double dt = 1.0 / (f_guess * per_period);
  double lo = kInf, hi = -kInf, prev = e.floor_y(t0), first = -1.0, last = -1.0;
  int crossings = 0;
  for (int k = 1; k <= periods * per_period; ++k) {
    const double t = t0 + k * dt, y = e.floor_y(t);
    lo = std::min(lo, y);
    hi = std::max(hi, y);
    if (prev < 0.0 && y >= 0.0) {
      const double tc = t - dt * y / (y - prev);
      if (first < 0.0) first = tc;
      last = tc;
      ++crossings;
    }
    prev = y;
  }
  *f = crossings > 1 ? (crossings - 1) / (last - first) : 0.0;
  *amplitude = 0.5 * (hi - lo);
}

/// Requests a change, checks where it applies, that y_f is continuous there, and measures the
/// new motion.
void change_and_check(Engine& e, double frequency_hz, double gamma, double amplitude_m,
                      double want_f, double want_a) {
  const double f_old = e.floor().frequency_hz();
  const double a_old = e.floor().amplitude_m;
  const double now = e.time();
  const VibrationChange c = e.request_vibration(frequency_hz, gamma, amplitude_m);
  ASSERT_TRUE(e.pending_vibration().has_value());
  EXPECT_NEAR(c.frequency_hz, want_f, 1e-12 * want_f);
  EXPECT_NEAR(c.amplitude_m, want_a, 1e-12 * want_a);
  EXPECT_NEAR(c.gamma, want_a * std::pow(2 * kPi * want_f, 2) / e.scene().gravity_mps2, 1e-9);
  const double ta = c.applies_from_s;
  EXPECT_GE(ta, now);
  EXPECT_LE(ta - now, 0.5 / f_old + 1e-12) << "not within half a period";
  // Applied where the floor is at its mean height.
  EXPECT_LE(std::abs(e.floor_y(ta)), 1e-9 * a_old);

  const double eps = 1e-7;
  e.advance_to(ta - eps);
  ASSERT_TRUE(e.pending_vibration().has_value()) << "applied early";
  const double y_before = e.floor_y(ta - eps), y_old_at = e.floor_y(ta);
  e.advance_to(ta + eps);
  ASSERT_FALSE(e.pending_vibration().has_value()) << "not applied";
  const double y_after = e.floor_y(ta + eps), y_new_at = e.floor_y(ta);
  const double v_max = std::max(a_old * 2 * kPi * f_old, want_a * 2 * kPi * want_f);
  EXPECT_LE(std::abs(y_new_at - y_old_at), 1e-9 * std::max(a_old, want_a)) << "the floor jumps";
  EXPECT_LE(std::abs(y_after - y_before), 2 * eps * v_max * (1 + 1e-6)) << "the floor jumps";

  double f = 0.0, a = 0.0;
  measure_floor(e, ta + eps, want_f, 10, &f, &a);
  EXPECT_NEAR(f, want_f, 1e-6 * want_f);
  EXPECT_NEAR(a, want_a, 1e-5 * want_a);
  EXPECT_NEAR(e.floor().frequency_hz(), want_f, 1e-12 * want_f);
  EXPECT_NEAR(e.floor().amplitude_m, want_a, 1e-12 * want_a);
}

TEST(EngineVibration, ChangesApplyContinuouslyWithinHalfAPeriod) {
  Scene s;
  s.seed = 2;
  Engine e(s);
  const double g = s.gravity_mps2, d0 = s.granule_diameter_m;
  e.advance_to(0.2);
  // Gamma stays near the paper's 3.6, where the default collapse model keeps the bed
  // fluidised (EngineCollapse covers other values).
  // Frequency only: Gamma is kept, so A follows.
  change_and_check(e, 15.0, 0.0, 0.0, 15.0, 3.6 * g / std::pow(2 * kPi * 15.0, 2));
  EXPECT_NEAR(e.gamma(), 3.6, 1e-12);
  // Amplitude only: the frequency is kept (Gamma = 4.0).
  e.advance_to(e.time() + 0.0123);
  const double a4 = 4.0 * g / std::pow(2 * kPi * 15.0, 2);
  change_and_check(e, 0.0, 0.0, a4, 15.0, a4);
  // Gamma only.
  e.advance_to(e.time() + 0.031);
  change_and_check(e, 0.0, 3.6, 0.0, 15.0, 3.6 * g / std::pow(2 * kPi * 15.0, 2));
  // Back to 10 Hz, giving both frequency and Gamma.
  change_and_check(e, 10.0, 3.6, 0.0, 10.0, 3.6 * g / std::pow(2 * kPi * 10.0, 2));
  // The bed keeps running on the new floor: nothing below it, nothing overlapping.
  Geometry worst;
  const double t0 = e.time();
  for (int k = 1; k <= 60; ++k) {
    e.advance_to(t0 + 0.005 * k);
    const Geometry gm = check_geometry(e);
    worst.max_overlap_m = std::max(worst.max_overlap_m, gm.max_overlap_m);
    worst.max_floor_penetration_m =
        std::max(worst.max_floor_penetration_m, gm.max_floor_penetration_m);
  }
  EXPECT_LE(worst.max_overlap_m, 1e-9 * d0);
  EXPECT_LE(worst.max_floor_penetration_m, 1e-9 * d0);
  EXPECT_LE(std::abs(e.energy_balance_error_J()), 1e-9 * e.kinetic_energy_J());
}

TEST(EngineVibration, BadRequestsThrowAndChangeNothing) {
  Scene s;
  Engine e(s);
  e.advance_to(0.05);
  const double nan = std::nan("");
  struct Bad {
    double f, gamma, a;
    const char* why;
  };
  const Bad bad[] = {
      {nan, 0, 0, "NaN frequency"},
      {10, nan, 0, "NaN gamma"},
      {10, 0, nan, "NaN amplitude"},
      {kInf, 0, 0, "inf frequency"},
      {10, kInf, 0, "inf gamma"},
      {10, 0, kInf, "inf amplitude"},
      {-1, 0, 0, "negative frequency"},
      {10, -1, 0, "negative gamma"},
      {10, 0, -1e-3, "negative amplitude"},
      {10, 3, 1e-3, "gamma and amplitude"},
      {10, 0, 0.3, "amplitude reaching the ceiling"},
      {2e5, 0, 0, "frequency above the carried 500 Hz"},
      {600, 0, 0, "frequency above the carried 500 Hz"},
      {10, 25, 0, "Gamma above the carried 20"},
  };
  const double f0 = e.floor().frequency_hz(), a0 = e.floor().amplitude_m;
  for (const Bad& b : bad) {
    EXPECT_THROW(e.request_vibration(b.f, b.gamma, b.a), std::invalid_argument) << b.why;
    EXPECT_FALSE(e.pending_vibration().has_value()) << b.why;
  }
  e.advance_to(0.2);
  EXPECT_EQ(e.floor().frequency_hz(), f0);
  EXPECT_EQ(e.floor().amplitude_m, a0);
}

// --- collapse remedy away from Gamma = 3.6 ---------------------------------------------------

// Users change f and Gamma while the bed runs (DESIGN 1, 5), and the wavelength tests vary
// them. With the default remedy (TC, t_c = 1e-5 s, plus lift-off) the bed must keep running
// at other vibrations too, not only at the paper's Gamma = 3.6, f = 10 Hz.
// TC alone (the default) cascades when the bed is pressed into a crystal on the floor
// (Gamma = 2, or 5): the watchdog then stops it cleanly (next test). The minimum rebound
// speed (collapse.v_rebound_mps = 1e-2) carries these vibrations to the end.
TEST(EngineCollapse, MinimumReboundRunsAtOtherVibrations) {
  struct Vibration {
    double f, gamma;
  };
  for (const Vibration v : {Vibration{10, 2.0}, Vibration{20, 2.0}, Vibration{10, 5.0}}) {
    Scene s;
    s.frequency_hz = v.f;
    s.gamma = v.gamma;
    s.v_rebound_mps = 1e-2;
    Engine e(s);
    const auto start = std::chrono::steady_clock::now();
    std::string error;
    try {
      e.advance_to(1.2);
    } catch (const CollapseError& err) {
      error = err.what();
    }
    EXPECT_TRUE(error.empty()) << "f = " << v.f << " Hz, Gamma = " << v.gamma
                               << ": stopped at t = " << e.time() << " s after "
                               << wall_seconds_since(start) << " s wall: " << error.substr(0, 120);
  }
  // The same through a change while running: 10 Hz -> 20 Hz (Gamma kept), then A = 2.5 mm.
  Scene s;
  s.seed = 2;
  s.v_rebound_mps = 1e-2;
  Engine e(s);
  std::string error;
  try {
    e.advance_to(0.2);
    e.advance_to(e.request_vibration(20.0, 0.0, 0.0).applies_from_s + 0.0123);
    e.advance_to(e.request_vibration(0.0, 0.0, 2.5e-3).applies_from_s + 0.5);
  } catch (const CollapseError& err) {
    error = err.what();
  }
  EXPECT_TRUE(error.empty()) << "after the changes: stopped at t = " << e.time()
                             << " s: " << error.substr(0, 120);
}

// The bed rises with Gamma: its mean granule height above the mean floor, averaged over
// 0.5 .. 1 s, grows from Gamma = 2 (a layer barely lifted) over 3.6 to 5. Collapse knobs
// explicit (TC, t_c = 1e-5 s, minimum rebound 1e-2 m/s): every run must complete.
TEST(EngineCollapse, BedRisesWithGamma) {
  std::vector<double> height_d0;
  for (const double gamma : {2.0, 3.6, 5.0}) {
    Scene s;
    s.gamma = gamma;
    s.intruders.clear();
    s.collapse = CollapseModel::TC;
    s.tc_s = 1e-5;
    s.v_crit_mps = 1e-6;
    s.v_rebound_mps = 1e-2;
    Engine e(s);
    double sum = 0.0;
    int samples = 0;
    for (int k = 1; k <= 100; ++k) {
      ASSERT_NO_THROW(e.advance_to(0.01 * k)) << "Gamma = " << gamma << ": stopped";
      if (k <= 50) continue;
      for (const DiskState& d : e.snapshot()) sum += d.position_m.y() / s.granule_diameter_m;
      samples += static_cast<int>(e.num_disks());
    }
    height_d0.push_back(sum / samples);
    std::printf("Gamma = %.1f: mean granule height %.2f d0 over 0.5 .. 1 s\n", gamma,
                height_d0.back());
    EXPECT_LE(std::abs(e.energy_balance_error_J()), 1e-9 * e.kinetic_energy_J() + 1e-15);
  }
  EXPECT_LT(height_d0[0], height_d0[1]);
  EXPECT_LT(height_d0[1], height_d0[2]);
  EXPECT_LT(height_d0[0], 0.7 * height_d0[2]);
}

// --- watchdog -------------------------------------------------------------------------------

TEST(EngineWatchdog, ZenoCascadeThrowsInsteadOfHanging) {
  for (std::uint64_t seed : {4u, 6u}) {
    Scene s;
    s.seed = seed;
    s.collapse = CollapseModel::VCrit;
    s.v_crit_mps = 0.0;
    s.v_rebound_mps = 0.0;  // no remedy at all (the default has the minimum rebound)
    Engine e(s);
    const auto start = std::chrono::steady_clock::now();
    std::string message;
    try {
      e.advance_to(2.0);
    } catch (const CollapseError& err) {
      message = err.what();
    }
    const double wall_s = wall_seconds_since(start);
    std::printf("seed %llu: %s after %.2f s wall at t = %.6f s\n",
                static_cast<unsigned long long>(seed),
                message.empty() ? "no CollapseError" : "CollapseError", wall_s, e.time());
    EXPECT_FALSE(message.empty()) << "seed " << seed << ": no CollapseError";
    EXPECT_NE(message.find("Zeno"), std::string::npos) << message;
    EXPECT_LT(wall_s, 20.0) << "seed " << seed;
    EXPECT_LT(e.time(), 0.2) << "seed " << seed << ": the cascade is at the first landing";
  }
}

}  // namespace
}  // namespace vibrobed

// The explicit-state constructor and the event observer (APIs for physics tests).
TEST(EngineExplicitStates, HeadOnPairCollidesAtContactAndObserverSeesIt) {
  vibrobed::Scene s;
  s.gamma = 0.0;
  s.gravity_mps2 = 0.0;
  s.periodic_x = false;
  s.width_d0 = 20;
  s.granule_granule = {0.0, -1.0, 0.0};  // e = 1, frictionless
  s.restitution = vibrobed::RestitutionModel::Constant;
  const double d0 = s.granule_diameter_m, m = s.granule_mass_kg;
  vibrobed::DiskState a = vibrobed::test::make_disk(5 * d0, 10 * d0, 0.5 * d0, m),
                      b = vibrobed::test::make_disk(8 * d0, 10 * d0, 0.5 * d0, m);
  a.velocity_mps = {0.1, 0.0};
  b.velocity_mps = {-0.1, 0.0};
  vibrobed::Engine e(s, {a, b});
  std::vector<vibrobed::EventRecord> pairs;
  e.set_event_observer([&](const vibrobed::EventRecord& r) {
    if (r.type == vibrobed::EventType::Pair) pairs.push_back(r);
  });
  e.advance_to(0.02);  // contact after (3 d0 - d0) / 0.2 m/s = 15 ms
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_NEAR(pairs[0].time_s, 2 * d0 / 0.2, 1e-12);
  EXPECT_NEAR(pairs[0].gap_m, 0.0, 1e-12);
  EXPECT_EQ(pairs[0].partner_counter_predicted, pairs[0].partner_counter_now);
  EXPECT_NEAR(pairs[0].after_i.velocity_mps.x(), -0.1, 1e-12);
  EXPECT_NEAR(e.disk(1).velocity_mps.x(), 0.1, 1e-12);
}

TEST(EngineExplicitStates, RefusesOverlapAndOutOfBox) {
  vibrobed::Scene s;
  const double d0 = s.granule_diameter_m, m = s.granule_mass_kg;
  vibrobed::DiskState a = vibrobed::test::make_disk(5 * d0, 10 * d0, 0.5 * d0, m);
  vibrobed::DiskState b = a;
  b.position_m.x() += 0.5 * d0;
  EXPECT_THROW(vibrobed::Engine(s, {a, b}), vibrobed::SceneError);
  b.position_m = {5 * d0, 0.0};  // below the floor's top
  EXPECT_THROW(vibrobed::Engine(s, {a, b}), vibrobed::SceneError);
}

// The overlap check is a sweep along x (all pairs took 48 s for 1e5 disks). Oracle: all pairs,
// every periodic image; the sweep must find an overlap exactly when the oracle does, across
// the periodic seam too, and report the pair the all-pairs order meets first.
TEST(EngineExplicitStates, OverlapSweepAgreesWithAllPairs) {
  vibrobed::Scene s;
  s.width_d0 = 6.0;
  const double d0 = s.granule_diameter_m, m = s.granule_mass_kg, w = s.width_m();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0.0, 1.0);
  int overlapping = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const bool periodic = trial % 2 == 0;
    s.periodic_x = periodic;
    std::vector<vibrobed::DiskState> disks;
    const int n = 2 + trial % 9;
    for (int k = 0; k < n; ++k) {
      const double a = d0 * (k == 0 && trial % 3 == 0 ? 1.2 : 0.5);  // one bigger disk
      const double x = periodic ? w * ux(rng) : a + (w - 2 * a) * ux(rng);
      disks.push_back(vibrobed::test::make_disk(x, (12 + 4 * ux(rng)) * d0, a, m));
    }
    std::string expected;
    for (int i = 0; i < n && expected.empty(); ++i)
      for (int j = i + 1; j < n && expected.empty(); ++j)
        for (double shift : {-w, 0.0, w}) {
          if (!periodic && shift != 0.0) continue;
          const vibrobed::Vec2 dr(disks[j].position_m.x() + shift - disks[i].position_m.x(),
                                  disks[j].position_m.y() - disks[i].position_m.y());
          if (dr.norm() < disks[i].radius_m + disks[j].radius_m) {
            expected = "initial disk " + std::to_string(j) + ": overlaps disk " + std::to_string(i);
            break;
          }
        }
    std::string got;
    try {
      vibrobed::Engine e(s, disks);
    } catch (const vibrobed::SceneError& err) {
      got = err.what();
    }
    if (!expected.empty()) ++overlapping;
    if (expected.empty()) {
      EXPECT_EQ(got, "") << "trial " << trial;
    } else {
      EXPECT_NE(got.find(expected), std::string::npos)
          << "trial " << trial << ": expected '" << expected << "', got '" << got << "'";
    }
  }
  // Both outcomes must occur, or the comparison says nothing.
  EXPECT_GT(overlapping, 50);
  EXPECT_LT(overlapping, 350);
}

TEST(EngineExplicitStates, FindsAnOverlapAcrossThePeriodicSeam) {
  vibrobed::Scene s;
  const double d0 = s.granule_diameter_m, m = s.granule_mass_kg, w = s.width_m();
  const vibrobed::DiskState a = vibrobed::test::make_disk(0.2 * d0, 10 * d0, 0.5 * d0, m),
                            b = vibrobed::test::make_disk(w - 0.3 * d0, 10 * d0, 0.5 * d0, m);
  try {
    vibrobed::Engine e(s, {a, b});
    ADD_FAILURE() << "the images at 0.5 d0 apart overlap";
  } catch (const vibrobed::SceneError& err) {
    EXPECT_NE(std::string(err.what()).find("initial disk 1: overlaps disk 0"), std::string::npos)
        << err.what();
  }
}
