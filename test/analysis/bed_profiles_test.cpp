// Bed profiles: number density and granular temperature about the phase-resolved mean flow.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vibrobed/analysis/bed_profiles.hpp"

namespace vibrobed::analysis {
namespace {

TEST(BedProfiles, TemperatureIsTheVarianceAboutTheMeanAtEachPhase) {
  // Bin [2, 3) d0: at phase 0.1 the disks move up with +u, at phase 0.6 down with -u, each with
  // a thermal spread sigma in x and y. The driven flow +-u is not heat: T = sigma^2.
  BedProfileAccumulator acc(0, 5, 20);
  std::mt19937_64 gen(3);
  const double u = 0.3, sigma = 0.05;
  std::normal_distribution<double> noise(0.0, sigma);
  const int snapshots = 400, per = 10;
  for (int k = 0; k < snapshots; ++k) {
    acc.begin_snapshot();
    const double phase = k % 2 == 0 ? 0.1 : 0.6;
    const double vy = k % 2 == 0 ? u : -u;
    for (int i = 0; i < per; ++i) acc.add(phase, 2.5, noise(gen), vy + noise(gen));
  }
  const BedProfile p = bed_profile(acc, 12.0);
  // Density: 10 disks per snapshot in one d0 row of a 12 d0 box.
  EXPECT_NEAR(p.n[2], 10.0 / 12.0, 1e-12);
  EXPECT_EQ(p.n[0], 0.0);
  EXPECT_TRUE(std::isnan(p.T[0]));
  // 4000 samples: the variance estimate is good to a few per cent.
  EXPECT_NEAR(p.T[2], sigma * sigma, 0.06 * sigma * sigma);
  EXPECT_NEAR(p.T_bed, p.T[2], 1e-15);
  EXPECT_NEAR(p.h_cm_d0, 2.5, 1e-12);
  // One mean over all phases would count the flow: T ~ sigma^2 + u^2 / 2.
  EXPECT_LT(p.T[2], 0.1 * u * u);
}

TEST(BedProfiles, HeightsOutsideTheBinsAreCountedNotBinned) {
  BedProfileAccumulator acc(-1, 3, 4);  // bins [-1, 0), [0, 1), [1, 2)
  acc.begin_snapshot();
  acc.add(0.0, -0.5, 0, 0);
  acc.add(0.0, 1.5, 0, 0);
  acc.add(0.0, 2.0, 0, 0);   // above the last bin
  acc.add(0.0, -3.0, 0, 0);  // below the first
  acc.add(0.0, std::nan(""), 0, 0);
  EXPECT_EQ(acc.above(), 3);
  const BedProfile p = bed_profile(acc, 1.0);
  EXPECT_EQ(p.n[0], 1.0);
  EXPECT_EQ(p.n[1], 0.0);
  EXPECT_EQ(p.n[2], 1.0);
  EXPECT_THROW(BedProfileAccumulator(0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace vibrobed::analysis
