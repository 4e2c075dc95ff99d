// The rest state (src/core/engine_rest.cpp): a bed at rest on a floor that accelerates slower
// than g is frozen onto the floor and costs no events until something changes it.
//
// Checked as behaviour and physics: a still-floor bed comes to rest and then takes no events;
// frozen, every disk rides the floor rigidly (gaps to the floor and between disks constant);
// the energy balance holds through freeze and wake; a vibration change above 1 g, a ramp that
// crosses 1 g and an insertion wake it; a disk in free fall is never frozen; a driven bed
// (Gamma > 1) never checks, so its trajectory is bit-identical with the rest state off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/scene.hpp"

namespace vibrobed {
namespace {

Scene bed(double gamma) {
  Scene s;
  s.name = "rest_state";
  s.intruders.clear();
  s.gamma = gamma;
  return s;
}

void expect_geometry_ok(const Engine& e, const char* when) {
  const test::Geometry g = test::check_geometry(e);
  const double d0 = e.granule_diameter_m();
  EXPECT_TRUE(g.finite) << when;
  EXPECT_LE(g.max_overlap_m, 1e-9 * d0) << when;
  EXPECT_LE(g.max_floor_penetration_m, e.scene().floor_tolerance_m + 1e-9 * d0) << when;
}

// Gamma = 0: the lattice lands (t = 0.12 s) and settles; the bed must freeze and then take
// no events at all. Measured before the rest state: 7.5e6 events per simulated second.
TEST(RestState, StillFloorBedFreezesAndThenCostsNoEvents) {
  Engine e(bed(0.0));
  e.advance_to(0.5);
  ASSERT_TRUE(e.resting()) << "a still-floor bed must be at rest by 0.5 s";
  EXPECT_EQ(e.stats().rest_freezes, 1u);
  const std::uint64_t events = e.stats().events.total();
  const std::vector<DiskState> before = e.snapshot();
  e.advance_to(10.0);
  EXPECT_EQ(e.stats().events.total(), events) << "a frozen bed takes no events";
  const std::vector<DiskState> after = e.snapshot();
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_EQ(after[i].position_m, before[i].position_m) << "disk " << i;
    EXPECT_EQ(after[i].velocity_mps.norm(), 0.0);
    EXPECT_EQ(after[i].omega_radps, 0.0);
  }
  expect_geometry_ok(e, "frozen at t = 10 s");
  EXPECT_NEAR(e.energy_balance_error_J(), 0.0, 1e-12);
  std::printf("[ rest     ] Gamma = 0: frozen at %llu events; 0 events from 0.5 s to 10 s\n",
              static_cast<unsigned long long>(events));
}

// Gamma = 0.8 at 10 Hz: frozen, the bed rides the floor: every disk's height above the floor
// and every disk's x stay as they were, and the velocities are the floor's.
TEST(RestState, FrozenBedRidesTheFloorRigidly) {
  Engine e(bed(0.8));
  e.advance_to(0.6);
  ASSERT_TRUE(e.resting());
  const std::vector<DiskState> s0 = e.snapshot();
  const double yf0 = e.floor_y(e.time());
  for (double t : {0.6125, 0.625, 0.65, 0.7, 1.0}) {
    e.advance_to(t);
    ASSERT_TRUE(e.resting());
    const double yf = e.floor_y(t), vf = e.floor_vy(t);
    const std::vector<DiskState> s = e.snapshot();
    for (std::size_t i = 0; i < s.size(); ++i) {
      EXPECT_EQ(s[i].position_m.x(), s0[i].position_m.x());
      EXPECT_NEAR(s[i].position_m.y() - yf, s0[i].position_m.y() - yf0, 1e-15);
      EXPECT_EQ(s[i].velocity_mps.y(), vf);
    }
    expect_geometry_ok(e, "riding the floor");
    EXPECT_NEAR(e.energy_balance_error_J(), 0.0, 1e-12);
  }
}

// A change above 1 g wakes the bed at the instant it applies: the bed is fluidised again,
// the energy balance holds across the wake.
TEST(RestState, VibrationAboveOneGWakesTheBed) {
  Engine e(bed(0.5));
  e.advance_to(0.6);
  ASSERT_TRUE(e.resting());
  const VibrationChange c = e.request_vibration_exact(10.0, 3.6);
  e.advance_to(c.applies_from_s + 0.3);
  EXPECT_FALSE(e.resting());
  EXPECT_EQ(e.stats().rest_wakes, 1u);
  EXPECT_GT(e.kinetic_energy_J() / e.num_disks(), 0.5 * e.scene().granule_mass_kg * 0.05 * 0.05)
      << "at Gamma = 3.6 the bed must be fluidised again";
  e.advance_to(c.applies_from_s + 1.0);
  EXPECT_FALSE(e.resting()) << "a bed driven above 1 g is never frozen";
  EXPECT_EQ(e.stats().rest_freezes, 1u);
  expect_geometry_ok(e, "after the wake");
  EXPECT_NEAR(e.energy_balance_error_J(), 0.0, 1e-9 * std::abs(e.potential_energy_J()));
}

// A ramp from Gamma 0.5 to 3 crosses 1 g in its middle: the bed wakes when the ramp starts
// (the segment's bound exceeds g), not when the floor happens to pass 1 g.
TEST(RestState, RampThroughOneGWakesAtItsStart) {
  Scene s = bed(0.5);
  ProtocolStep st;
  st.at_s = 0.8;
  st.gamma = 3.0;
  st.ramp_s = 0.5;
  s.protocol = {st};
  Engine e(s);
  e.advance_to(0.79);
  ASSERT_TRUE(e.resting());
  e.advance_to(0.95);  // the ramp has started; Gamma is still below 1 (0.5 + 2.5 * 0.3)
  EXPECT_FALSE(e.resting());
  EXPECT_GE(e.stats().rest_wakes, 1u);
  e.advance_to(1.6);
  EXPECT_FALSE(e.resting());
  expect_geometry_ok(e, "after the ramp");
}

// An intruder inserted above a frozen bed wakes it; it falls onto the bed, which comes to
// rest again with the intruder in it.
TEST(RestState, InsertionWakesTheBedAndItRestsAgain) {
  Engine e(bed(0.0));
  e.advance_to(0.6);
  ASSERT_TRUE(e.resting());
  const IntruderRequest q = e.request_intruder(5.0, 1.0, 40.0, e.time());
  ASSERT_TRUE(q.accepted) << q.message;
  e.advance_to(0.62);
  EXPECT_FALSE(e.resting());
  const std::size_t k = *e.intruder_index();
  const double y_start = e.disk(k).position_m.y();
  e.advance_to(2.0);
  EXPECT_TRUE(e.resting()) << "the bed must rest again after the intruder lands";
  EXPECT_EQ(e.stats().rest_freezes, 2u);
  EXPECT_LT(e.disk(k).position_m.y(), y_start - 10.0 * e.granule_diameter_m());
  expect_geometry_ok(e, "rested again with the intruder");
  EXPECT_NEAR(e.energy_balance_error_J(), 0.0, 1e-12);
}

// Weak gravity: a disk released at rest 50 d0 above the floor falls slowly (0.5 m/s^2 gains
// only 5e-3 m/s per 10 ms, less than rest_speed): the check interval grows to
// 4 rest_speed / g, so the falling disk is never taken for a resting one (with 10 ms checks
// it would have been frozen in mid-air at t = 0.05 s).
TEST(RestState, AFallingDiskIsNeverFrozen) {
  Scene s = bed(0.0);
  s.gravity_mps2 = 0.5;
  const double d0 = s.granule_diameter_m, m = s.granule_mass_kg;
  DiskState d;
  d.position_m = Vec2(10.0 * d0, 50.0 * d0);
  d.radius_m = 0.5 * d0;
  d.mass_kg = m;
  d.inertia_kgm2 = 0.5 * m * d.radius_m * d.radius_m;
  Engine e(s, {d});
  e.advance_to(0.4);  // fallen 4 cm of 7.4
  EXPECT_LT(e.disk(0).position_m.y(), 30.0 * d0);
  EXPECT_GT(e.disk(0).position_m.y(), 10.0 * d0);
  EXPECT_FALSE(e.resting());
  EXPECT_EQ(e.stats().rest_freezes, 0u);
  e.advance_to(60.0);  // bounced down to the minimum rebound's hops: now it rests
  EXPECT_TRUE(e.resting());
  // Frozen within one hop of the floor: launched at <= rest_speed, it rises <= v^2 / 2g.
  EXPECT_LT(e.disk(0).position_m.y() - 0.5 * d0,
            s.rest_speed_mps * s.rest_speed_mps / (2.0 * s.gravity_mps2));
}

// A driven bed never runs a rest check: the trajectory with the rest state on is the one
// with it off, bit for bit.
TEST(RestState, DrivenBedIsBitIdenticalWithTheRestStateOff) {
  Scene on = bed(3.6);
  Scene off = on;
  off.rest_speed_mps = 0.0;
  Engine a(on), b(off);
  a.advance_to(0.5);
  b.advance_to(0.5);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  EXPECT_EQ(a.stats().events.total(), b.stats().events.total());
  EXPECT_EQ(a.stats().rest_freezes, 0u);
}

// Off (rest_speed_mps = 0), the still-floor bed keeps buzzing at the minimum rebound speed.
TEST(RestState, OffKeepsTheBuzz) {
  Scene s = bed(0.0);
  s.rest_speed_mps = 0.0;
  Engine e(s);
  e.advance_to(0.35);
  const std::uint64_t n0 = e.stats().events.total();
  e.advance_to(0.4);
  EXPECT_FALSE(e.resting());
  EXPECT_GT(e.stats().events.total() - n0, 100000u) << "the buzz costs ~7.5e6 events/s";
}

}  // namespace
}  // namespace vibrobed
