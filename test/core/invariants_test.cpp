// Engine::check_invariants must see what it is there to see: each kind of violation, built by
// hand, is reported with its depth, and a valid state reports none. (The engine never produces
// such states, so they are made here through check_disk_geometry, the checker the engine uses.)
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/engine.hpp"

namespace vibrobed {
namespace {

constexpr double kD = 1.5e-3, kW = 30 * kD, kH = 200 * kD;

DiskState disk_at(double x, double y) {
  return test::make_disk(x, y, 0.5 * kD, 1e-5);
}

TEST(CheckInvariants, ValidStateReportsNothing) {
  const std::vector<DiskState> s{disk_at(5 * kD, 5 * kD), disk_at(6.01 * kD, 5 * kD)};
  const InvariantReport r = check_disk_geometry(s, 0.0, kH, kW, false);
  EXPECT_TRUE(r.ok(0.0));
  EXPECT_LE(r.max_overlap_m, 0.0);
}

TEST(CheckInvariants, ReportsEachViolationWithItsDepth) {
  // overlap of 0.25 d0
  InvariantReport r = check_disk_geometry({disk_at(5 * kD, 5 * kD), disk_at(5.75 * kD, 5 * kD)},
                                          0.0, kH, kW, false);
  EXPECT_NEAR(r.max_overlap_m, 0.25 * kD, 1e-15);
  EXPECT_FALSE(r.ok(0.1 * kD));
  // overlap across the periodic seam only
  r = check_disk_geometry({disk_at(0.2 * kD, 5 * kD), disk_at(kW - 0.3 * kD, 5 * kD)}, 0.0, kH, kW,
                          true);
  EXPECT_NEAR(r.max_overlap_m, 0.5 * kD, 1e-15);
  // below the floor by 0.1 d0 (floor at 1 d0)
  r = check_disk_geometry({disk_at(5 * kD, 1.4 * kD)}, kD, kH, kW, false);
  EXPECT_NEAR(r.max_below_floor_m, 0.1 * kD, 1e-15);
  EXPECT_FALSE(r.ok(0.05 * kD));
  // above the ceiling by 0.2 d0
  r = check_disk_geometry({disk_at(5 * kD, kH - 0.3 * kD)}, 0.0, kH, kW, false);
  EXPECT_NEAR(r.max_above_ceiling_m, 0.2 * kD, 1e-15);
  // beyond the left wall by 0.3 d0, and not counted in a periodic box
  r = check_disk_geometry({disk_at(0.2 * kD, 5 * kD)}, 0.0, kH, kW, false);
  EXPECT_NEAR(r.max_outside_walls_m, 0.3 * kD, 1e-15);
  r = check_disk_geometry({disk_at(0.2 * kD, 5 * kD)}, 0.0, kH, kW, true);
  EXPECT_EQ(r.max_outside_walls_m, 0.0);
  // NaN velocity
  DiskState bad = disk_at(5 * kD, 5 * kD);
  bad.velocity_mps.x() = std::numeric_limits<double>::quiet_NaN();
  r = check_disk_geometry({bad, disk_at(8 * kD, 5 * kD)}, 0.0, kH, kW, false);
  EXPECT_EQ(r.non_finite, 1u);
  EXPECT_FALSE(r.ok(1.0));
}

TEST(CheckInvariants, EngineReportsItsOwnStateThroughTheSameChecker) {
  Scene s;
  s.num_granules = 60;
  Engine e(s);
  e.advance_to(0.3);
  const InvariantReport direct = e.check_invariants();
  const InvariantReport geometry =
      check_disk_geometry(e.snapshot(), e.floor_y(e.time()), e.ceiling_m(), e.width_m(), true);
  EXPECT_EQ(direct.max_overlap_m, geometry.max_overlap_m);
  EXPECT_EQ(direct.max_below_floor_m, geometry.max_below_floor_m);
  EXPECT_TRUE(direct.ok(1e-9));
}

}  // namespace
}  // namespace vibrobed
