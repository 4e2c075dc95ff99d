// Jammed contacts (src/core/engine_jam.cpp): a collapse rule's collision in a solid is
// resolved as one plastic, frictionless cluster.
//
// Checked as behaviour and physics:
//  - the scene that stopped (a square-stacked column of 4-disk rings in a 4 d0 periodic box)
//    runs to its end, and stops with collapse.jam_clusters off (the test can fail);
//  - every cluster conserves momentum (no moving boundary in it), never gains energy, and
//    leaves no touching pair of its disks approaching (brute force over its members);
//  - the engine's energy books and the snapshots agree through the clusters;
//  - a bed that never jams (the main scene) is bit-identical with the treatment off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/event_prediction.hpp"
#include "vibrobed/core/scene.hpp"

namespace vibrobed {
namespace {

// A bed of n granules in a box of w d0, with one e0 and mu for every contact.
Scene box(const char* name, int n, double w_d0, bool periodic, double f_hz, double gamma, double e0,
          double mu, double ceiling_d0) {
  Scene s;
  s.name = name;
  s.intruders.clear();
  s.num_granules = n;
  s.width_d0 = w_d0;
  s.periodic_x = periodic;
  s.frequency_hz = f_hz;
  s.gamma = gamma;
  s.granule_granule.e0 = s.granule_wall.e0 = e0;
  s.granule_granule.mu = s.granule_wall.mu = mu;
  s.ceiling_d0 = ceiling_d0;
  return s;
}

// The property test's first stop before the treatment (docs/engine.md, "Jammed contacts"):
// friction holds a square stacking, and every row is a ring of 4 disks with gaps of 1e-19 m.
Scene ring_column() {
  return box("ring_column", 175, 4, true, 131, 5.5, 0.14, 1.4, 400);
}

TEST(JammedContacts, ARingColumnRunsToTheEndAndStopsWithoutTheTreatment) {
  const Scene s = ring_column();
  Engine e(s);
  ASSERT_NO_THROW(e.advance_to(0.2));  // off, it stops at t = 0.10 s
  const test::Geometry g = test::check_geometry(e);
  EXPECT_TRUE(g.finite);
  EXPECT_LE(g.max_overlap_m, 1e-9 * s.granule_diameter_m);
  EXPECT_GT(e.stats().jam_clusters, 1000u) << "the column never jammed: the test lost its scene";
  EXPECT_LE(std::abs(e.energy_balance_error_J()), 1e-9 * e.stats().energy_from_floor_J);
  std::printf("[ jam      ] ring column: 0.2 s, %llu events, %llu clusters (%llu rigid)\n",
              static_cast<unsigned long long>(e.stats().events.total()),
              static_cast<unsigned long long>(e.stats().jam_clusters),
              static_cast<unsigned long long>(e.stats().jam_rigid));

  Scene off = s;
  off.jam_clusters = false;
  Engine e_off(off);
  EXPECT_THROW(e_off.advance_to(0.2), CollapseError) << "off, the column ran: the test is moot";
}

// A row of 3 disks between the side walls of a 3 d0 box (a scene the property over random
// scenes stopped, 1 of 300 with rapidcheck seed 12345, before wall collisions started
// clusters; here rebuilt by hand): wall collisions against a disk touching behind start
// clusters, and the run keeps the invariants through a live change to Gamma = 3.5.
TEST(JammedContacts, ARowBetweenTwoWallsRunsToTheEnd) {
  const Scene s = box("wall_row", 60, 3, false, 1.93642, 0.14, 0.4, 0.8, 366.471);
  Engine e(s);
  int wall_clusters = 0;
  e.set_event_observer([&](const EventRecord& r) {
    if (r.type == EventType::Wall && r.outcome.plastic) ++wall_clusters;
  });
  ASSERT_NO_THROW({
    e.advance_to(0.1);
    e.request_vibration_exact(4.16869, 3.49);
    e.advance_to(0.3);
  });
  const test::Geometry g = test::check_geometry(e);
  EXPECT_TRUE(g.finite);
  EXPECT_LE(g.max_overlap_m, 1e-9 * s.granule_diameter_m);
  EXPECT_LE(g.max_wall_penetration_m, 1e-9 * s.granule_diameter_m);
  EXPECT_LE(std::abs(e.energy_balance_error_J()), 1e-9 * e.stats().energy_from_floor_J);
  std::printf("[ jam      ] wall row: %llu clusters, %d of them started by a wall collision\n",
              static_cast<unsigned long long>(e.stats().jam_clusters), wall_clusters);
  EXPECT_GT(wall_clusters, 0) << "no wall collision jammed: the test lost its scene";
}

double kinetic(const DiskState& d) {
  return 0.5 * d.mass_kg * d.velocity_mps.squaredNorm() +
         0.5 * d.inertia_kgm2 * d.omega_radps * d.omega_radps;
}

// Every cluster, checked from the observer's states: momentum (when no moving boundary took
// part), energy, and no touching pair of its disks left approaching.
TEST(JammedContacts, EveryClusterConservesMomentumLosesEnergyAndLeavesNoPairApproaching) {
  const Scene s = ring_column();
  Engine e(s);
  const double d0 = s.granule_diameter_m, width = e.width_m();
  int clusters = 0, checked_pairs = 0, with_boundary = 0;
  double worst_momentum = 0.0, worst_gain = 0.0, worst_closing = 0.0;
  e.set_event_observer([&](const EventRecord& r) {
    if (!r.outcome.plastic) return;
    ++clusters;
    std::vector<DiskState> before{r.before_i, r.before_j}, after{r.after_i, r.after_j};
    before.insert(before.end(), r.cluster_before.begin(), r.cluster_before.end());
    after.insert(after.end(), r.cluster_after.begin(), r.cluster_after.end());
    Vec2 p0 = Vec2::Zero(), p1 = Vec2::Zero();
    double k0 = 0.0, k1 = 0.0, scale = 0.0;
    for (std::size_t k = 0; k < before.size(); ++k) {
      p0 += before[k].mass_kg * before[k].velocity_mps;
      p1 += after[k].mass_kg * after[k].velocity_mps;
      k0 += kinetic(before[k]);
      k1 += kinetic(after[k]);
      scale += before[k].mass_kg * before[k].velocity_mps.norm();
    }
    // A cluster against a wall or the ceiling loses momentum to it; against a still wall it
    // still only loses energy.
    bool boundary = false;
    for (const DiskState& d : after) {
      const double y = d.position_m.y();
      if (e.scene().ceiling_m() - y - d.radius_m < 1e-9 * d0) boundary = true;
      if (r.cluster_floor_work) boundary = true;
    }
    if (boundary) {
      ++with_boundary;
    } else {
      worst_momentum = std::max(worst_momentum, (p1 - p0).norm() / std::max(scale, 1e-300));
    }
    if (!r.cluster_floor_work) worst_gain = std::max(worst_gain, (k1 - k0) / std::max(k0, 1e-300));
    // Brute force over the cluster's pairs (periodic images in x).
    for (std::size_t a = 0; a < after.size(); ++a) {
      for (std::size_t b = a + 1; b < after.size(); ++b) {
        for (double shift : {-width, 0.0, width}) {
          Vec2 dr = after[b].position_m - after[a].position_m;
          dr.x() += shift;
          const double sigma = after[a].radius_m + after[b].radius_m;
          if (dr.norm() - sigma > 1e-9 * d0) continue;
          ++checked_pairs;
          const Vec2 n = dr.normalized();
          const double closing = (after[a].velocity_mps - after[b].velocity_mps).dot(n);
          worst_closing = std::max(worst_closing, closing / (kSlowestClosingRate_per_s * sigma));
        }
      }
    }
  });
  e.advance_to(0.12);
  std::printf(
      "[ jam      ] %d clusters (%d against a boundary), %d touching pairs checked: momentum "
      "error %.2g, energy gain %.2g, closing speed %.2g of the ignored rate\n",
      clusters, with_boundary, checked_pairs, worst_momentum, worst_gain, worst_closing);
  ASSERT_GT(clusters, 100);
  EXPECT_GT(checked_pairs, clusters);
  EXPECT_LE(worst_momentum, 1e-12);
  EXPECT_LE(worst_gain, 1e-12);
  // No touching pair of a cluster closes faster than pair_contact_time ignores.
  EXPECT_LE(worst_closing, 1.0);
}

// The main scene never takes a cluster (its first landing included): with the treatment off
// its trajectory is the same bit for bit.
TEST(JammedContacts, AFluidisedBedIsBitIdenticalWithTheTreatmentOff) {
  Scene on;
  on.intruders.clear();
  Scene off = on;
  off.jam_clusters = false;
  Engine a(on), b(off);
  a.advance_to(1.0);
  b.advance_to(1.0);
  EXPECT_EQ(a.stats().jam_clusters, 0u);
  EXPECT_EQ(a.stats().events.total(), b.stats().events.total());
  EXPECT_EQ(a.state_hash(), b.state_hash());
}

}  // namespace
}  // namespace vibrobed
