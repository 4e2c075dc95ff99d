// Eq. 8 fits on the paper's grid (d/d0 = 1, 3, ..., 23; m/m0 = 1, 2, 4, 8) with known laws.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "vibrobed/analysis/power_law_fit.hpp"
#include "vibrobed/analysis/stats.hpp"

namespace va = vibrobed::analysis;

namespace {

const va::PowerLaw kPaperLaw{19.1e-4, -0.74, 0.37};  // k = 19.1 cm^2/s in m^2/s

std::vector<va::DiffusionPoint> paper_grid(const va::PowerLaw& law) {
  std::vector<va::DiffusionPoint> pts;
  for (double m : {1.0, 2.0, 4.0, 8.0}) {
    for (int d = 1; d <= 23; d += 2) pts.push_back({m, double(d), law.predict(m, d), 0.0});
  }
  return pts;
}

/// Multiplicative log-normal noise: D -> D exp(sigma_i N(0,1)); D_stderr = sigma_i D so
/// that sigma_lnD = D_stderr / D = sigma_i exactly.
std::vector<va::DiffusionPoint> noisy(std::mt19937_64& rng, std::vector<va::DiffusionPoint> pts,
                                      const std::vector<double>& sigma) {
  std::normal_distribution<double> N01;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    pts[i].D_m2ps *= std::exp(sigma[i] * N01(rng));
    pts[i].D_stderr_m2ps = sigma[i] * pts[i].D_m2ps;
  }
  return pts;
}

struct Spread {
  va::RunningStats k, alpha, beta;                 // estimates
  va::RunningStats k_se, alpha_se, beta_se, chi2;  // reported
};

Spread repeat(std::uint64_t seed, int reps, const std::vector<double>& sigma,
              const va::PowerLawOptions& opt) {
  std::mt19937_64 rng(seed);
  Spread s;
  const auto exact = paper_grid(kPaperLaw);
  for (int r = 0; r < reps; ++r) {
    const va::PowerLawFit f = va::fit_power_law(noisy(rng, exact, sigma), opt);
    s.k.add(f.law.k);
    s.alpha.add(f.law.alpha);
    s.beta.add(f.law.beta);
    s.k_se.add(f.k_stderr);
    s.alpha_se.add(f.alpha_stderr);
    s.beta_se.add(f.beta_stderr);
    s.chi2.add(f.reduced_chi_square);
  }
  return s;
}

}  // namespace

TEST(PowerLawFit, ExactLawOnThePapersGridIsRecovered) {
  for (const va::PowerLaw& law :
       {kPaperLaw, va::PowerLaw{3e-3, -0.5, 0.5}, va::PowerLaw{1e-5, 0.2, -1.3}}) {
    const va::PowerLawFit f = va::fit_power_law(paper_grid(law));
    EXPECT_NEAR(f.law.k / law.k, 1.0, 1e-10);
    EXPECT_NEAR(f.law.alpha, law.alpha, 1e-10);
    EXPECT_NEAR(f.law.beta, law.beta, 1e-10);
    EXPECT_NEAR(f.alpha_stderr, 0.0, 1e-10);
    EXPECT_NEAR(f.r_squared, 1.0, 1e-10);
    EXPECT_EQ(f.n, 48);
    EXPECT_EQ(f.excluded_nonpositive_D, 0);
  }
}

TEST(PowerLawFit, NoisyFitIsWithinItsErrorsAndTheErrorsMatchTheSpread) {
  const double sigma = 0.15;
  const std::vector<double> sig(48, sigma);
  std::mt19937_64 rng(31);
  const va::PowerLawFit f = va::fit_power_law(noisy(rng, paper_grid(kPaperLaw), sig));
  EXPECT_NEAR(f.law.alpha, kPaperLaw.alpha, 3.0 * f.alpha_stderr);
  EXPECT_NEAR(f.law.beta, kPaperLaw.beta, 3.0 * f.beta_stderr);
  EXPECT_NEAR(f.law.k, kPaperLaw.k, 3.0 * f.k_stderr);
  EXPECT_NEAR(std::sqrt(f.reduced_chi_square), sigma, 0.3 * sigma);

  const Spread s = repeat(99, 200, sig, {});
  EXPECT_NEAR(s.alpha_se.mean() / s.alpha.stddev(), 1.0, 0.2);
  EXPECT_NEAR(s.beta_se.mean() / s.beta.stddev(), 1.0, 0.2);
  EXPECT_NEAR(s.k_se.mean() / s.k.stddev(), 1.0, 0.2);
  EXPECT_NEAR(s.alpha.mean(), kPaperLaw.alpha, 3.0 * s.alpha.standard_error());
  EXPECT_NEAR(s.beta.mean(), kPaperLaw.beta, 3.0 * s.beta.standard_error());
}

TEST(PowerLawFit, WeightedFitUsesTheErrorsAndBeatsTheUnweightedOne) {
  std::vector<double> sig;
  for (int i = 0; i < 48; ++i) sig.push_back(i % 3 == 0 ? 0.4 : 0.05);  // heteroscedastic
  va::PowerLawOptions weighted;
  weighted.weighted = true;
  va::PowerLawOptions absolute = weighted;
  absolute.absolute_sigma = true;

  const Spread w = repeat(123, 200, sig, weighted);
  const Spread a = repeat(123, 200, sig, absolute);
  const Spread u = repeat(123, 200, sig, {});
  // Same data, same estimates; only the error scaling differs.
  EXPECT_DOUBLE_EQ(w.alpha.mean(), a.alpha.mean());
  EXPECT_NEAR(a.alpha_se.mean() / a.alpha.stddev(), 1.0, 0.2);
  EXPECT_NEAR(a.beta_se.mean() / a.beta.stddev(), 1.0, 0.2);
  EXPECT_NEAR(a.k_se.mean() / a.k.stddev(), 1.0, 0.2);
  EXPECT_NEAR(w.alpha_se.mean() / w.alpha.stddev(), 1.0, 0.2);
  EXPECT_NEAR(w.beta_se.mean() / w.beta.stddev(), 1.0, 0.2);
  EXPECT_NEAR(w.chi2.mean(), 1.0, 0.1);  // the sigmas are right: reduced chi^2 ~ 1
  // Absolute errors do not depend on the data at all.
  EXPECT_LT(a.alpha_se.stddev(), 1e-12);
  // Weighting is much more efficient here.
  EXPECT_LT(w.alpha.stddev(), 0.7 * u.alpha.stddev());
  EXPECT_LT(w.beta.stddev(), 0.7 * u.beta.stddev());
  // And the unweighted errors still describe the unweighted spread.
  EXPECT_NEAR(u.alpha_se.mean() / u.alpha.stddev(), 1.0, 0.2);
}

TEST(PowerLawFit, NonPositiveDAreExcludedAndCounted) {
  auto pts = paper_grid(kPaperLaw);
  pts[3].D_m2ps = 0.0;
  pts[17].D_m2ps = -2e-4;
  pts[20].D_m2ps = std::nan("");
  va::PowerLawFit f = va::fit_power_law(pts);
  EXPECT_EQ(f.n, 45);
  EXPECT_EQ(f.excluded_nonpositive_D, 3);
  EXPECT_NEAR(f.law.alpha, kPaperLaw.alpha, 1e-10);

  // Weighted: a point without a usable stderr is excluded too.
  for (auto& p : pts) p.D_stderr_m2ps = 0.1 * std::abs(p.D_m2ps);
  pts[5].D_stderr_m2ps = 0.0;
  va::PowerLawOptions opt;
  opt.weighted = true;
  f = va::fit_power_law(pts, opt);
  EXPECT_EQ(f.n, 44);
  EXPECT_EQ(f.excluded_bad_stderr, 1);
  EXPECT_NEAR(f.law.beta, kPaperLaw.beta, 1e-10);
}

TEST(PowerLawFit, TooFewOrDegeneratePointsThrow) {
  auto pts = paper_grid(kPaperLaw);
  std::vector<va::DiffusionPoint> few(pts.begin(), pts.begin() + 3);
  few.push_back({8.0, 5.0, -1.0, 0.0});  // 4 points, one unusable
  try {
    va::fit_power_law(few);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("need at least 4"), std::string::npos) << e.what();
  }
  // one mass only: alpha undetermined
  std::vector<va::DiffusionPoint> one_mass(pts.begin(), pts.begin() + 12);
  EXPECT_THROW(va::fit_power_law(one_mass), std::invalid_argument);
  pts[0].mass_ratio = 0.0;
  EXPECT_THROW(va::fit_power_law(pts), std::invalid_argument);
}
