// MSD and diffusion fit against walks of known answer: ballistic motion (exact) and Gaussian
// random walks x_{n+1} = x_n + sqrt(2 D dt) N(0,1), whose OLS-fitted D has an exactly known
// variance (below).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "vibrobed/analysis/diffusion_fit.hpp"
#include "vibrobed/analysis/msd.hpp"
#include "vibrobed/analysis/stats.hpp"

namespace va = vibrobed::analysis;

namespace {

constexpr double kDt = 0.01;   // s
constexpr int kSamples = 141;  // t = 0 .. 1.4 s, the intruder's life
constexpr double kD = 5e-4;    // 5 cm^2/s in m^2/s
constexpr int kWalkers = 400;

std::vector<va::Trajectory> random_walks(std::mt19937_64& rng, int walkers, double D) {
  std::normal_distribution<double> N01;
  const double step = std::sqrt(2.0 * D * kDt);
  std::vector<va::Trajectory> trials(static_cast<std::size_t>(walkers));
  for (va::Trajectory& tr : trials) {
    tr.reserve(kSamples);
    double x = 0.37;  // arbitrary start: the MSD is relative to x(0)
    for (int n = 0; n < kSamples; ++n) {
      tr.push_back({n * kDt, x});
      x += step * N01(rng);
    }
  }
  return trials;
}

/// Exact standard deviation of the OLS D on [t_start, t_end] for `walkers` Brownian walkers:
/// m(t) = mean of x(t)^2 with x Gaussian, Cov(x(s)^2, x(t)^2) = 2 (2 D min(s,t))^2, so
/// Cov(m(s), m(t)) = 8 D^2 min(s,t)^2 / walkers; the slope is sum c_j m(t_j) with OLS weights
/// c_j = (t_j - tbar) / Sxx, and D = slope / 2.
double analytic_D_stddev(int walkers, double D, double t_start, double t_end) {
  std::vector<double> t;
  for (int n = 0; n < kSamples; ++n) {
    const double tn = n * kDt;
    if (tn >= t_start - 1e-9 && tn <= t_end + 1e-9) t.push_back(tn);
  }
  const double tbar = va::mean(t);
  double sxx = 0.0;
  for (double v : t) sxx += (v - tbar) * (v - tbar);
  double var_slope = 0.0;
  for (double a : t) {
    for (double b : t) {
      const double m = std::min(a, b);
      var_slope += (a - tbar) * (b - tbar) / (sxx * sxx) * 8.0 * D * D * m * m / walkers;
    }
  }
  return 0.5 * std::sqrt(var_slope);
}

}  // namespace

TEST(Msd, BallisticMotionGivesVSquaredTSquared) {
  const std::vector<double> v{0.3, -0.1, 0.05, 0.2};  // m/s
  std::vector<va::Trajectory> trials;
  for (double vi : v) {
    va::Trajectory tr;
    for (int n = 0; n < 50; ++n) tr.push_back({n * kDt, 1.0 + vi * n * kDt});
    trials.push_back(tr);
  }
  double v2 = 0.0;
  for (double vi : v) v2 += vi * vi / v.size();
  std::vector<double> v_sq;
  for (double vi : v) v_sq.push_back(vi * vi);
  const double sd_v2 = va::sample_stddev(v_sq);

  const va::MsdCurve c = va::mean_square_displacement(trials);
  ASSERT_EQ(c.t_s.size(), 50u);
  for (std::size_t n = 0; n < 50; ++n) {
    const double t = n * kDt;
    EXPECT_NEAR(c.t_s[n], t, 1e-15);
    EXPECT_NEAR(c.msd_m2[n], v2 * t * t, 1e-15 + 1e-12 * v2 * t * t);
    EXPECT_EQ(c.count[n], 4);
    EXPECT_NEAR(c.stderr_m2[n], sd_v2 * t * t / 2.0, 1e-15 + 1e-12 * sd_v2 * t * t);
  }
  EXPECT_EQ(c.msd_m2[0], 0.0);
}

TEST(Msd, TrialsOfDifferentLengthsAverageOverThoseReachingEachTime) {
  const std::vector<va::Trajectory> trials{
      {{0.0, 0.0}, {0.1, 1.0}, {0.2, 2.0}},
      {{0.0, 5.0}, {0.1, 8.0}, {0.2, 9.0}, {0.3, 11.0}, {0.4, 5.0}},
  };
  const va::MsdCurve c = va::mean_square_displacement(trials);
  ASSERT_EQ(c.count, (std::vector<int>{2, 2, 2, 1, 1}));
  EXPECT_DOUBLE_EQ(c.msd_m2[1], (1.0 + 9.0) / 2.0);
  EXPECT_DOUBLE_EQ(c.msd_m2[2], (4.0 + 16.0) / 2.0);
  EXPECT_DOUBLE_EQ(c.msd_m2[3], 36.0);
  EXPECT_DOUBLE_EQ(c.msd_m2[4], 0.0);
  EXPECT_DOUBLE_EQ(c.stderr_m2[1], 4.0);  // sd of {1, 9} is 4 sqrt(2), over sqrt(2)
  EXPECT_TRUE(std::isnan(c.stderr_m2[3]));
  EXPECT_NEAR(c.t_s[4], 0.4, 1e-15);
}

TEST(Msd, RejectsInconsistentEnsembles) {
  EXPECT_THROW(va::mean_square_displacement({}), std::invalid_argument);
  EXPECT_THROW(va::mean_square_displacement({{{0.0, 0.0}}, {}}), std::invalid_argument);
  // irregular spacing
  EXPECT_THROW(va::mean_square_displacement({{{0.0, 0.0}, {0.1, 0.0}, {0.25, 0.0}}}),
               std::invalid_argument);
  // another rate
  EXPECT_THROW(va::mean_square_displacement({{{0.0, 0.0}, {0.1, 0.0}}, {{0.0, 0.0}, {0.2, 0.0}}}),
               std::invalid_argument);
  // absolute time instead of time since insertion
  EXPECT_THROW(va::mean_square_displacement({{{0.0, 0.0}, {0.1, 0.0}}, {{0.6, 0.0}, {0.7, 0.0}}}),
               std::invalid_argument);
  EXPECT_THROW(va::mean_square_displacement({{{0.0, 0.0}, {0.1, std::nan("")}}}),
               std::invalid_argument);
  // first samples within one period of each other are fine (sampling on a global clock)
  EXPECT_NO_THROW(
      va::mean_square_displacement({{{0.003, 0.0}, {0.103, 0.0}}, {{0.008, 0.0}, {0.108, 0.0}}}));
}

TEST(DiffusionFit, ExactLineRecoversSlopeAndInterceptOnThePapersWindow) {
  va::MsdCurve c;
  for (int n = 0; n < kSamples; ++n) {
    const double t = n * kDt;
    c.t_s.push_back(t);
    // a curved start (relaxation) that the window must exclude
    c.msd_m2.push_back(t < 0.195 ? 0.0 : 2.0 * kD * t + 3e-5);
    c.stderr_m2.push_back(0.0);
    c.count.push_back(10);
  }
  const va::DiffusionFit f = va::fit_diffusion(c);
  EXPECT_EQ(f.points, 121);  // t = 0.20, 0.21, ..., 1.40 inclusive
  EXPECT_NEAR(f.D_m2ps, kD, 1e-14);
  EXPECT_NEAR(f.intercept_m2, 3e-5, 1e-15);
  EXPECT_NEAR(f.D_fit_stderr_m2ps, 0.0, 1e-14);
  EXPECT_TRUE(std::isnan(f.D_bootstrap_stderr_m2ps));
  EXPECT_EQ(f.stderr_m2ps(), f.D_fit_stderr_m2ps);
  EXPECT_THROW(va::fit_diffusion(c, 1.0, 1.015), std::invalid_argument);  // 2 points
  EXPECT_THROW(va::fit_diffusion(c, 1.0, 0.5), std::invalid_argument);
}

TEST(DiffusionFit, RandomWalkOfKnownDIsRecovered) {
  std::mt19937_64 rng(20240611);
  const auto trials = random_walks(rng, kWalkers, kD);
  const va::MsdCurve c = va::mean_square_displacement(trials);
  // MSD itself: 2 D t within 4 of its own standard errors at a few times
  for (int n : {20, 70, 140}) {
    EXPECT_NEAR(c.msd_m2[n], 2.0 * kD * n * kDt, 4.0 * c.stderr_m2[n]) << "n = " << n;
  }
  const va::DiffusionFit f =
      va::fit_diffusion(trials, va::kPaperFitStart_s, va::kPaperFitEnd_s, /*seed=*/42);
  const double sd = analytic_D_stddev(kWalkers, kD, va::kPaperFitStart_s, va::kPaperFitEnd_s);
  EXPECT_EQ(f.trials, kWalkers);
  EXPECT_EQ(f.points, 121);
  EXPECT_NEAR(f.D_m2ps, kD, 3.0 * f.D_bootstrap_stderr_m2ps);
  EXPECT_NEAR(f.D_m2ps, kD, 3.0 * sd);
  EXPECT_EQ(f.stderr_m2ps(), f.D_bootstrap_stderr_m2ps);
  // The OLS error ignores the correlation of MSD points: it is far too small.
  EXPECT_LT(f.D_fit_stderr_m2ps, 0.5 * sd);
}

TEST(DiffusionFit, BootstrapErrorMatchesTheSpreadOverRepeatedEnsembles) {
  std::mt19937_64 rng(777);
  const int ensembles = 200;
  std::vector<double> D;
  std::vector<double> bootstrap_se;
  for (int e = 0; e < ensembles; ++e) {
    const auto trials = random_walks(rng, kWalkers, kD);
    const int resamples = e < 4 ? va::kDefaultBootstrapResamples : 0;
    const va::DiffusionFit f =
        va::fit_diffusion(trials, va::kPaperFitStart_s, va::kPaperFitEnd_s, 1000 + e, resamples);
    D.push_back(f.D_m2ps);
    if (resamples > 0) bootstrap_se.push_back(f.D_bootstrap_stderr_m2ps);
  }
  const double spread = va::sample_stddev(D);
  const double analytic = analytic_D_stddev(kWalkers, kD, va::kPaperFitStart_s, va::kPaperFitEnd_s);
  // The spread of 200 ensembles has ~5 % relative error; the analytic value is exact.
  EXPECT_NEAR(spread / analytic, 1.0, 0.2);
  EXPECT_NEAR(va::mean(D), kD, 3.0 * spread / std::sqrt(ensembles));  // unbiased
  for (double se : bootstrap_se) {
    EXPECT_GT(se, analytic / 1.5);
    EXPECT_LT(se, analytic * 1.5);
    EXPECT_GT(se, spread / 1.5);
    EXPECT_LT(se, spread * 1.5);
  }
}

TEST(DiffusionFit, BootstrapIsDeterministicPerSeed) {
  std::mt19937_64 rng(5);
  auto trials = random_walks(rng, 60, kD);
  // uneven lengths: a third of the trials end early
  for (std::size_t i = 0; i < trials.size(); i += 3) trials[i].resize(90);
  const auto a = va::fit_diffusion(trials, 0.2, 1.4, 9, 300);
  const auto b = va::fit_diffusion(trials, 0.2, 1.4, 9, 300);
  const auto c = va::fit_diffusion(trials, 0.2, 1.4, 10, 300);
  EXPECT_EQ(a.D_bootstrap_stderr_m2ps, b.D_bootstrap_stderr_m2ps);
  EXPECT_NE(a.D_bootstrap_stderr_m2ps, c.D_bootstrap_stderr_m2ps);
  EXPECT_NEAR(a.D_bootstrap_stderr_m2ps / c.D_bootstrap_stderr_m2ps, 1.0, 0.2);
  EXPECT_TRUE(std::isfinite(a.D_bootstrap_stderr_m2ps));
  const auto none = va::fit_diffusion(trials, 0.2, 1.4, 9, 0);
  EXPECT_TRUE(std::isnan(none.D_bootstrap_stderr_m2ps));
  EXPECT_EQ(none.D_m2ps, a.D_m2ps);
  EXPECT_THROW(va::fit_diffusion(trials, 0.2, 1.4, 9, -1), std::invalid_argument);
}
