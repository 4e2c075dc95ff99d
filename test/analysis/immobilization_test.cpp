// The hold criterion (+-lambda/4 of the trough) on trajectories with known answers, and the
// Wilson interval against tabulated values.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vibrobed/analysis/immobilization.hpp"

namespace vibrobed::analysis {
namespace {

Trajectory line(double x0, double v, double t_end, double dt = 0.01) {
  Trajectory t;
  for (int i = 0; i * dt <= t_end + 1e-12; ++i) t.push_back({i * dt, x0 + v * i * dt});
  return t;
}

TEST(HoldExcursion, DriftHasTheAnalyticExcursion) {
  // x = 1 + 0.5 t: x_ref = mean over [0.2, 0.4] = 1 + 0.5 * 0.3; the farthest point is at
  // t = 1.4: 0.5 * (1.4 - 0.3) = 0.55; the net displacement over [0.2, 1.4] is 0.6.
  const Excursion e = hold_excursion(line(1.0, 0.5, 2.0), {0.2, 1.4, 0.2});
  EXPECT_NEAR(e.x_ref_m, 1.15, 1e-12);
  EXPECT_NEAR(e.max_excursion_m, 0.55, 1e-12);
  EXPECT_NEAR(e.net_displacement_m, 0.6, 1e-12);
  const Excursion still = hold_excursion(line(-3.0, 0.0, 2.0), {0.2, 1.4, 0.2});
  EXPECT_EQ(still.max_excursion_m, 0.0);
}

TEST(HoldExcursion, AnExcursionBeforeTheHoldDoesNotCount) {
  Trajectory t = line(0.0, 0.0, 2.0);
  for (auto& s : t)
    if (s.t_s < 0.15) s.x_m = 5.0;  // the landing: far away, before the hold starts
  EXPECT_EQ(hold_excursion(t, {0.2, 1.4, 0.2}).max_excursion_m, 0.0);
  t[100].x_m = 0.3;  // t = 1.0: inside the hold
  EXPECT_NEAR(hold_excursion(t, {0.2, 1.4, 0.2}).max_excursion_m, 0.3, 1e-12);
}

TEST(HoldExcursion, RefusesWindowsTheTrajectoryDoesNotCover) {
  EXPECT_THROW(hold_excursion(line(0, 0, 1.0), {0.2, 1.4, 0.2}), std::invalid_argument);
  EXPECT_THROW(hold_excursion(line(0, 0, 2.0), {0.5, 0.4, 0.2}), std::invalid_argument);
  EXPECT_THROW(hold_excursion(line(0, 0, 2.0), {0.2, 1.4, 0.0}), std::invalid_argument);
  Trajectory late = line(0, 0, 2.0);
  late.erase(late.begin(), late.begin() + 50);  // starts at 0.5 s
  EXPECT_THROW(hold_excursion(late, {0.2, 1.4, 0.2}), std::invalid_argument);
  Trajectory bad = line(0, 0, 2.0);
  bad[7].x_m = std::nan("");
  EXPECT_THROW(hold_excursion(bad, {0.2, 1.4, 0.2}), std::invalid_argument);
}

TEST(WilsonInterval, MatchesTabulatedValues) {
  // Wilson score intervals at z = 1.96 (e.g. Brown, Cai and DasGupta 2001, and direct
  // evaluation of the closed form).
  auto [lo0, hi0] = wilson_interval(0, 20);
  EXPECT_NEAR(lo0, 0.0, 1e-12);
  EXPECT_NEAR(hi0, 0.1611, 1e-4);
  auto [lo, hi] = wilson_interval(10, 20);
  EXPECT_NEAR(lo, 0.2993, 1e-4);
  EXPECT_NEAR(hi, 0.7007, 1e-4);
  auto [lo20, hi20] = wilson_interval(20, 20);
  EXPECT_NEAR(lo20, 0.8389, 1e-4);
  EXPECT_NEAR(hi20, 1.0, 1e-12);
  auto [le, he] = wilson_interval(0, 0);
  EXPECT_EQ(le, 0.0);
  EXPECT_EQ(he, 1.0);
}

TEST(ImmobileFraction, BrownianWalkersAgreeWithTheReflectionPrinciple) {
  // Free 1D Brownian motion with D over the hold T: P(max_t |x(t) - x(0)| <= h) for small
  // h / sqrt(2 D T) is tiny, for large it is ~1; at h = 2 sqrt(2 D T) the two-sided
  // first-passage series gives (4/pi) sum_k (-1)^k/(2k+1) exp(-(2k+1)^2 pi^2 / 32) = 0.909
  // (reference x(0) instead of the window mean: a 1-sample reference window).
  std::mt19937_64 rng(7);
  const double D = 1e-4, dt = 1e-3, T = 1.0, h = 2.0 * std::sqrt(2 * D * T);
  std::normal_distribution<double> step(0.0, std::sqrt(2 * D * dt));
  std::vector<Excursion> ex;
  for (int trial = 0; trial < 4000; ++trial) {
    Trajectory t;
    double x = 0.0;
    for (int i = 0; i <= 1000; ++i) {
      t.push_back({i * dt, x});
      x += step(rng);
    }
    ex.push_back(hold_excursion(t, {0.0, T, 0.5 * dt}));
  }
  const ImmobileFraction f = immobile_fraction(ex, h);
  double series = 0.0;
  for (int k = 0; k < 20; ++k)
    series += (k % 2 ? -1.0 : 1.0) / (2 * k + 1) *
              std::exp(-(2 * k + 1) * (2 * k + 1) * M_PI * M_PI / 32.0);
  const double expected = 4.0 / M_PI * series;
  EXPECT_EQ(f.trials, 4000);
  // Discrete sampling misses a few crossings (the fraction is a little high): 3 sigma + 0.01.
  EXPECT_NEAR(f.fraction, expected, 3 * std::sqrt(expected * (1 - expected) / 4000) + 0.01);
  EXPECT_LE(f.lo95, f.fraction);
  EXPECT_GE(f.hi95, f.fraction);
}

}  // namespace
}  // namespace vibrobed::analysis
