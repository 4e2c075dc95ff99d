// Statistics with known answers: the bootstrap standard error of D against the spread of D
// over many independent synthetic ensembles (Gaussian random walks of known D), and the
// wavelength significance threshold by its value (z / sqrt(n - j)), not only by its flag.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "vibrobed/analysis/diffusion_fit.hpp"
#include "vibrobed/analysis/msd.hpp"
#include "vibrobed/analysis/stats.hpp"
#include "vibrobed/analysis/wavelength.hpp"

namespace va = vibrobed::analysis;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt_s = 0.01;
constexpr int kSamples = 141;  // t = 0 .. 1.4 s, the intruder's life
constexpr double kD_m2ps = 5e-4;

/// `walkers` Gaussian random walks x_{n+1} = x_n + sqrt(2 D dt) N(0, 1).
std::vector<va::Trajectory> walks(std::mt19937_64& rng, int walkers) {
  std::normal_distribution<double> N01;
  const double step = std::sqrt(2.0 * kD_m2ps * kDt_s);
  std::vector<va::Trajectory> trials(static_cast<std::size_t>(walkers));
  for (va::Trajectory& tr : trials) {
    double x = -0.2;
    for (int n = 0; n < kSamples; ++n) {
      tr.push_back({n * kDt_s, x});
      x += step * N01(rng);
    }
  }
  return trials;
}

// 400 independent ensembles of 30 walkers: the sample standard deviation of their D (4 %
// statistical error) is the true standard error; each ensemble's bootstrap estimate (200
// resamples), averaged over the ensembles, must match it within 10 %. A bootstrap drawing from
// part of the trials, or a scaled one, is off by 30 % or more.
TEST(KnownAnswerBootstrap, StandardErrorMatchesTheSpreadOverIndependentEnsembles) {
  std::mt19937_64 rng(31337);
  constexpr int kEnsembles = 400, kWalkers = 30;
  std::vector<double> D, se;
  for (int k = 0; k < kEnsembles; ++k) {
    const auto trials = walks(rng, kWalkers);
    const va::DiffusionFit f =
        va::fit_diffusion(trials, va::kPaperFitStart_s, va::kPaperFitEnd_s, 100 + k, 200);
    ASSERT_EQ(f.trials, kWalkers);
    D.push_back(f.D_m2ps);
    se.push_back(f.D_bootstrap_stderr_m2ps);
  }
  const double spread = va::sample_stddev(D), mean_se = va::mean(se);
  std::printf(
      "bootstrap: mean SE %.4e m^2/s, spread of D over %d ensembles %.4e m^2/s, ratio "
      "%.4f; mean D %.4e (true %.1e)\n",
      mean_se, kEnsembles, spread, mean_se / spread, va::mean(D), kD_m2ps);
  EXPECT_NEAR(mean_se / spread, 1.0, 0.10) << "bootstrap SE does not match the ensemble spread";
  EXPECT_NEAR(va::mean(D), kD_m2ps, 3.0 * spread / std::sqrt(kEnsembles));
  // And each ensemble's own estimate is close to it (the bootstrap's own noise is small).
  const double se_spread = va::sample_stddev(se);
  EXPECT_LT(se_spread, 0.35 * mean_se);
}

// A bootstrap resamples all the trials, whatever their order: an ensemble whose first half
// are copies of one walk and whose second half are independent walks must give the same
// standard error (to the resampling noise of 1000 resamples, ~3 %) in either order. A
// bootstrap that drew from the first half only would see no spread at all in one order.
TEST(KnownAnswerBootstrap, ResamplesEveryTrialWhateverTheirOrder) {
  std::mt19937_64 rng(99);
  std::vector<va::Trajectory> trials(20, walks(rng, 1).front());
  for (const va::Trajectory& t : walks(rng, 20)) trials.push_back(t);
  std::vector<va::Trajectory> reversed(trials.rbegin(), trials.rend());
  const double a = va::fit_diffusion(trials, 0.2, 1.4, 7, 1000).D_bootstrap_stderr_m2ps;
  const double b = va::fit_diffusion(reversed, 0.2, 1.4, 7, 1000).D_bootstrap_stderr_m2ps;
  std::printf("bootstrap SE %.4e (copies first) vs %.4e (copies last)\n", a, b);
  EXPECT_GT(a, 0.0);
  EXPECT_NEAR(a / b, 1.0, 0.15) << "the bootstrap does not resample every trial";
}

// The threshold is z / sqrt(n - j) at the peak lag j, and the normalised peak r = C(j) /
// var(h) (population variance), both computed here from the pattern; the flag is r >
// threshold, checked on both sides of it by moving z.
TEST(KnownAnswerWavelength, SignificanceThresholdIsZOverSqrtOfTheTermsAtThePeakLag) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> N01;
  const int n = 120;
  const double lambda = 20.0, bin = 1.0;
  std::vector<double> h;
  for (int i = 0; i < n; ++i)
    h.push_back(10.0 + 0.4 * std::cos(2 * kPi * (i + 0.5) * bin / lambda) + 0.15 * N01(rng));
  for (const double z : {3.0, 2.0, 4.5}) {
    va::WavelengthOptions opt;
    opt.significance_z = z;
    const va::WavelengthEstimate est = va::estimate_wavelength(h, bin, opt);
    ASSERT_TRUE(est.peak_found);
    const int j = est.peak_bin;
    EXPECT_NEAR(j, 20, 2);
    EXPECT_DOUBLE_EQ(est.threshold, z / std::sqrt(static_cast<double>(n - j))) << "z = " << z;
    // r from the definition.
    double mean = 0.0;
    for (double v : h) mean += v / n;
    double var = 0.0, c = 0.0;
    for (double v : h) var += (v - mean) * (v - mean) / n;
    for (int i = 0; i + j < n; ++i) c += (h[i] - mean) * (h[i + j] - mean);
    c /= (n - j);
    EXPECT_NEAR(est.normalized_peak, c / var, 1e-12);
    EXPECT_EQ(est.significant, est.normalized_peak > est.threshold);
    std::printf("z = %.1f: peak lag %d, r = %.4f, threshold %.4f\n", z, j, est.normalized_peak,
                est.threshold);
  }
  // Either side of the boundary z* = r sqrt(n - j).
  const va::WavelengthEstimate ref = va::estimate_wavelength(h, bin);
  const double z_star = ref.normalized_peak * std::sqrt(static_cast<double>(n - ref.peak_bin));
  va::WavelengthOptions lo, hi;
  lo.significance_z = z_star * (1 - 1e-6);
  hi.significance_z = z_star * (1 + 1e-6);
  EXPECT_TRUE(va::estimate_wavelength(h, bin, lo).significant);
  EXPECT_FALSE(va::estimate_wavelength(h, bin, hi).significant);
  // The default z is 3 (about 0.1 % false positives on white noise).
  EXPECT_EQ(va::WavelengthOptions{}.significance_z, 3.0);
  EXPECT_DOUBLE_EQ(ref.threshold, 3.0 / std::sqrt(static_cast<double>(n - ref.peak_bin)));
}

}  // namespace
