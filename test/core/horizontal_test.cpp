// Horizontal shaking, x_c(t) = A_x sin(2 pi f_x t + phi_x):
//  - frictionless: a bouncing disk's vertical orbit is the one without shaking (the floor's x
//    velocity has nothing to act through);
//  - with friction, each floor impact applies Walton's law to the slip relative to the moving
//    floor, u = vx - vx_floor + a omega: u' = -beta u, beta = min(beta0, -1 + mu (1 + e)
//    (1 + 1/q) |g_n| / |u|); with beta0 = 0 a disk sliding on a floor moving at constant
//    speed is brought to rolling with the floor in one impact, or by steps of
//    mu (1 + e) (1 + 1/q) |g_n|;
//  - side walls move with the container: every wall event is at contact, no disk ever
//    leaves the box;
//  - a disk resting on a still floor that shakes sideways feels friction only through its
//    impacts: its centre's velocity changes at most by mu g per unit time (Coulomb's bound,
//    since the mean normal impulse per unit time of a hopping disk is m g).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"

namespace vibrobed {
namespace {

using test::make_disk;

Scene one_disk(double mu, double beta0, double e0) {
  Scene s;
  s.num_granules = 1;
  s.intruders.clear();
  s.frequency_hz = 10;
  s.gamma = 1.5;
  s.restitution = RestitutionModel::Constant;
  s.granule_wall = {mu, beta0, e0};
  s.granule_granule = s.granule_wall;
  s.collapse = CollapseModel::VCrit;
  s.v_crit_mps = 0.0;
  s.v_rebound_mps = 0.0;
  return s;
}

TEST(HorizontalShaking, FrictionlessBounceIsUnchanged) {
  Scene still = one_disk(0.0, -1.0, 0.2);
  Scene shaken = still;
  shaken.horizontal_amplitude_m = 2e-3;
  shaken.horizontal_frequency_hz = 13.0;
  shaken.horizontal_phase_rad = 0.4;
  const double d0 = still.granule_diameter_m;
  DiskState d = make_disk(7.3 * d0, 12 * d0, 0.5 * d0, still.granule_mass_kg);
  d.velocity_mps = {0.05, 0.0};
  Engine a(still, {d}), b(shaken, {d});
  int floor_hits = 0;
  b.set_event_observer([&](const EventRecord& r) {
    if (r.type != EventType::Floor) return;
    ++floor_hits;
    EXPECT_NE(r.boundary_vx_mps, 0.0);
    EXPECT_EQ(r.after_i.velocity_mps.x(), r.before_i.velocity_mps.x());
    EXPECT_EQ(r.after_i.omega_radps, 0.0);
  });
  for (double t = 0.1; t <= 3.0; t += 0.1) {
    a.advance_to(t);
    b.advance_to(t);
    const DiskState sa = a.disk(0), sb = b.disk(0);
    ASSERT_NEAR(sa.position_m.y(), sb.position_m.y(), 1e-12 * d0) << "t = " << t;
    ASSERT_NEAR(sa.velocity_mps.y(), sb.velocity_mps.y(), 1e-10) << "t = " << t;
  }
  EXPECT_GT(floor_hits, 10);
}

// A floor moving sideways at (nearly) constant speed: f_x = 0.01 Hz, A_x = 1 m, phase 0, so
// over 1 s its x velocity stays 2 pi 0.01 m/s within 2e-3.
TEST(HorizontalShaking, EachFloorImpactFollowsWaltonsMapOnTheMovingFloor) {
  for (const double mu : {0.05, 0.5}) {
    Scene s = one_disk(mu, 0.0, 0.3);
    s.gamma = 0.0;           // a still floor in y: the disk bounces down from its start height
    s.v_rebound_mps = 1e-2;  // and would collapse onto it without the minimum rebound
    s.collapse = CollapseModel::TC;
    s.horizontal_amplitude_m = 1.0;
    s.horizontal_frequency_hz = 1.0;  // the validator's lowest f_x
    const double d0 = s.granule_diameter_m, a = 0.5 * d0, q = s.inertia_factor;
    DiskState d = make_disk(5 * d0, 8 * d0, a, s.granule_mass_kg);
    d.velocity_mps = {-0.5, 0.0};
    Engine e(s, {d});
    int impacts = 0, sliding = 0, sticking = 0;
    e.set_event_observer([&](const EventRecord& r) {
      if (r.type != EventType::Floor || impacts >= 6) return;
      ++impacts;
      const double ufl = r.boundary_vx_mps;
      const double u0 = r.before_i.velocity_mps.x() - ufl + a * r.before_i.omega_radps;
      const double u1 = r.after_i.velocity_mps.x() - ufl + a * r.after_i.omega_radps;
      const double gn = std::abs(r.before_i.velocity_mps.y() - r.boundary_vy_mps);
      const double e_n = r.outcome.e;    // as applied (the minimum rebound may raise it)
      if (std::abs(u0) < 1e-12) return;  // already rolling: nothing to check
      const double beta = std::min(0.0, -1.0 + mu * (1 + e_n) * (1 + 1 / q) * gn / std::abs(u0));
      EXPECT_NEAR(u1, -beta * u0, 1e-12) << "mu " << mu << ", impact " << impacts;
      (beta < 0.0 ? sliding : sticking) += 1;
    });
    e.advance_to(1.0);
    EXPECT_GE(impacts, 3) << "mu " << mu;
    if (mu == 0.05) EXPECT_GT(sliding, 0);
    if (mu == 0.5) EXPECT_GT(sticking, 0);
    std::printf("mu %.2f: %d impacts checked (%d sliding, %d sticking)\n", mu, impacts, sliding,
                sticking);
  }
}

TEST(HorizontalShaking, SideWallsMoveWithExactWallEvents) {
  Scene s;
  s.periodic_x = false;
  s.width_d0 = 20;
  s.num_granules = 80;
  s.intruders = {IntruderSpec{}};
  s.intruders[0].diameter_ratio = 5;
  s.intruders[0].insert_time_s = 0.3;
  s.horizontal_amplitude_m = 3e-3;
  s.horizontal_frequency_hz = 15.0;
  Engine e(s);
  int walls = 0;
  double worst_gap = 0.0;
  e.set_event_observer([&](const EventRecord& r) {
    if (r.type != EventType::Wall) return;
    ++walls;
    worst_gap = std::max(worst_gap, std::abs(r.gap_m));
    EXPECT_NEAR(r.boundary_vx_mps, e.container_vx(r.time_s), 1e-15);
  });
  double worst_out = 0.0;
  for (int k = 1; k <= 150; ++k) {
    e.advance_to(0.01 * k);
    const InvariantReport rep = e.check_invariants();
    worst_out = std::max(worst_out, rep.max_outside_walls_m);
    ASSERT_LE(rep.max_overlap_m, 1e-12) << "t = " << e.time();
  }
  std::printf("shaking walls: %d wall events, worst gap %.3g m, worst outside %.3g m\n", walls,
              worst_gap, worst_out);
  EXPECT_GT(walls, 100);
  EXPECT_LE(worst_gap, 1e-12);
  EXPECT_LE(worst_out, 1e-12);
}

TEST(HorizontalShaking, ARestingDiskIsDraggedAtMostByMuG) {
  Scene s = one_disk(0.3, 0.0, 0.5);
  s.gamma = 0.0;
  s.v_rebound_mps = 1e-2;  // the default minimum rebound keeps a resting disk hopping
  s.collapse = CollapseModel::TC;
  s.horizontal_amplitude_m = 5e-3;
  s.horizontal_frequency_hz = 10.0;  // A_x w^2 = 19.7 m/s^2 >> mu g = 2.9 m/s^2
  const double d0 = s.granule_diameter_m;
  DiskState d = make_disk(5 * d0, 0.5 * d0 + 1e-6, 0.5 * d0, s.granule_mass_kg);
  Engine e(s, {d});
  e.advance_to(0.2);
  const double mu_g = 0.3 * s.gravity_mps2;
  double worst = 0.0, v_max = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double t1 = e.time();
    const double v1 = e.disk(0).velocity_mps.x();
    e.advance_to(t1 + 0.01);
    const double dv = std::abs(e.disk(0).velocity_mps.x() - v1);
    worst = std::max(worst, dv / (0.01 * mu_g));
    v_max = std::max(v_max, std::abs(e.disk(0).velocity_mps.x()));
  }
  std::printf(
      "resting disk on a floor shaken sideways: worst |dvx/dt| = %.3f mu g, |vx| <= %.3g "
      "m/s (the floor: %.3g m/s)\n",
      worst, v_max, 5e-3 * 2 * kPi * 10.0);
  EXPECT_GT(v_max, 1e-3) << "the floor's motion must drag the disk";
  EXPECT_LT(worst, 1.15) << "friction through impacts beyond Coulomb's mu m g";
  EXPECT_LT(e.disk(0).position_m.y() - 0.5 * d0, 1e-4) << "the disk must stay on the floor";
}

}  // namespace
}  // namespace vibrobed
