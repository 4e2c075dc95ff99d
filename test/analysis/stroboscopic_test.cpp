// Stroboscopic h(x): the phase that carries the pattern is found and its wavelength measured.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "vibrobed/analysis/stroboscopic.hpp"

namespace vibrobed::analysis {
namespace {

// Positions drawn from h(x) ~ 1 + a cos(2 pi x / lambda) on [0, W) by rejection.
std::vector<double> patterned(std::mt19937_64& gen, int n, double W, double lambda, double a) {
  std::uniform_real_distribution<double> ux(0.0, W), uy(0.0, 1.0 + a);
  std::vector<double> x;
  while (static_cast<int>(x.size()) < n) {
    const double c = ux(gen);
    if (uy(gen) < 1.0 + a * std::cos(2.0 * M_PI * c / lambda)) x.push_back(c);
  }
  return x;
}

TEST(Stroboscopic, ThePatternedPhaseIsReportedWithItsWavelength) {
  const double W = 100.0, lambda = 25.0;
  StroboscopicHistogram h(W, 1.0, 4);
  std::mt19937_64 gen(5);
  for (int s = 0; s < 200; ++s) {
    h.add_snapshot(2, patterned(gen, 300, W, lambda, 0.8));  // the pattern at phase 2
    for (int k : {0, 1, 3}) h.add_snapshot(k, patterned(gen, 300, W, lambda, 0.0));
  }
  const StroboscopicHistogram::Choice c = h.best();
  EXPECT_EQ(c.phase, 2);
  ASSERT_TRUE(c.estimate.significant);
  EXPECT_NEAR(c.estimate.wavelength_m, lambda, 1.5);  // Eq. 7's finite-box bias is ~1 bin
  EXPECT_EQ(c.snapshots, 200);
  ASSERT_EQ(c.phase_wavelength_m.size(), 4u);
  EXPECT_NEAR(c.phase_wavelength_m[2], c.estimate.wavelength_m, 1e-12);
  EXPECT_EQ(c.density.size(), 100u);
}

TEST(Stroboscopic, NoPatternNoPhase) {
  StroboscopicHistogram h(10.0, 1.0, 3);
  // Every phase perfectly uniform: no autocorrelation peak anywhere.
  std::vector<double> x;
  for (int i = 0; i < 10; ++i) x.push_back(i + 0.5);
  for (int k = 0; k < 3; ++k) h.add_snapshot(k, x);
  const StroboscopicHistogram::Choice c = h.best();
  EXPECT_EQ(c.phase, -1);
  EXPECT_FALSE(c.estimate.significant);
  EXPECT_THROW(h.add_snapshot(3, x), std::out_of_range);
  EXPECT_THROW(StroboscopicHistogram(10.0, 1.0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace vibrobed::analysis
