// Eq. 7 autocorrelation and the wavelength peak search on patterns of known wavelength.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "vibrobed/analysis/wavelength.hpp"

namespace va = vibrobed::analysis;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kW = 100.0;  // container width (units of d0 here; the code is unit-agnostic)

std::vector<double> cosine_bed(double lambda, double bin, double amplitude = 0.5) {
  std::vector<double> h;
  for (double x = 0.5 * bin; x < kW; x += bin)
    h.push_back(1.0 + amplitude * std::cos(2 * kPi * x / lambda));
  return h;
}

}  // namespace

TEST(Wavelength, HistogramBinsAndNormalises) {
  va::HorizontalHistogram h(kW, 3.0);  // 100/3 -> 33 bins of 100/33
  EXPECT_EQ(h.bins(), 33u);
  EXPECT_DOUBLE_EQ(h.bin_width_m(), kW / 33.0);
  h.add_snapshot({0.0, 1.0, 50.0, 99.999, 100.0, -0.1, std::nan("")});
  h.add_snapshot({50.0});
  EXPECT_EQ(h.snapshots(), 2);
  EXPECT_EQ(h.out_of_range(), 3);
  EXPECT_DOUBLE_EQ(h.total(), 5.0);
  EXPECT_DOUBLE_EQ(h.counts()[0], 2.0);
  EXPECT_DOUBLE_EQ(h.counts()[16], 2.0);  // 50 / (100/33) = 16.5
  EXPECT_DOUBLE_EQ(h.counts()[32], 1.0);
  double integral = 0.0;
  for (double d : h.density()) integral += d * h.bin_width_m();
  EXPECT_NEAR(integral, 1.0, 1e-14);
  EXPECT_THROW(va::HorizontalHistogram(kW, 0.0), std::invalid_argument);
  EXPECT_THROW(va::HorizontalHistogram(kW, 200.0), std::invalid_argument);
}

TEST(Wavelength, AutocorrelationIsEq7OnTheBinGrid) {
  const std::vector<double> h{1, 3, 2, 5};
  // without the mean: C(j) = sum h_i h_{i+j} / (n - j)
  const auto raw = va::autocorrelation(h, false);
  EXPECT_DOUBLE_EQ(raw[0], (1 + 9 + 4 + 25) / 4.0);
  EXPECT_DOUBLE_EQ(raw[1], (3 + 6 + 10) / 3.0);
  EXPECT_DOUBLE_EQ(raw[3], 5.0);
  // with it: g = h - 2.75
  const auto c = va::autocorrelation(h, true);
  EXPECT_DOUBLE_EQ(c[2], ((1 - 2.75) * (2 - 2.75) + (3 - 2.75) * (5 - 2.75)) / 2.0);
  // a uniform bed: C flat at mean^2 without the mean, zero with it
  for (double v : va::autocorrelation(std::vector<double>(50, 4.0), false))
    EXPECT_DOUBLE_EQ(v, 16.0);
  for (double v : va::autocorrelation(std::vector<double>(50, 4.0), true)) EXPECT_DOUBLE_EQ(v, 0.0);
}

/// Peak shift of Eq. 7 itself for h = 1 + a cos(2 pi x / lambda) on [0, W) (continuous
/// limit, first order): the (W - l)^-1 integral over a window that is not a whole number of
/// half-periods adds sin terms that move the peak by
/// eps = -(1 + cos(4 pi W / lambda)) lambda^2 / (8 pi^2 (W - lambda)).
double eq7_peak_shift(double lambda) {
  return -(1.0 + std::cos(4 * kPi * kW / lambda)) * lambda * lambda /
         (8 * kPi * kPi * (kW - lambda));
}

TEST(Wavelength, CosinePatternsAreRecoveredWithinABin) {
  for (double lambda : {36.0, 25.0, 50.0}) {
    for (double bin : {1.0, 2.5}) {
      const va::WavelengthEstimate e = va::estimate_wavelength(cosine_bed(lambda, bin), bin);
      ASSERT_TRUE(e.peak_found) << "lambda = " << lambda << ", bin = " << bin;
      EXPECT_TRUE(e.significant);
      EXPECT_GT(e.normalized_peak, 0.9);
      EXPECT_EQ(e.value_or_nan(), e.wavelength_m);
      // The discrete search finds Eq. 7's own peak to a small fraction of a bin...
      EXPECT_NEAR(e.wavelength_m, lambda + eq7_peak_shift(lambda), 0.15) << "bin = " << bin;
      // ...which is within a bin of lambda, except where Eq. 7's bias exceeds a bin:
      EXPECT_NEAR(e.wavelength_m, lambda, bin + std::abs(eq7_peak_shift(lambda)));
      if (lambda != 50.0) {
        EXPECT_NEAR(e.wavelength_m, lambda, bin);
      }
    }
  }
  // Two whole wavelengths in the box is the worst case: Eq. 7 reads 48.7 for 50.
  EXPECT_NEAR(eq7_peak_shift(50.0), -1.27, 0.01);
}

TEST(Wavelength, WithoutTheMeanThePeakIsBiased) {
  // Without subtracting the mean, the cross terms mean * amplitude / (W - l) pull the peak to
  // shorter lags, by ~10 % here: the reason subtract_mean is the default.
  va::WavelengthOptions raw;
  raw.subtract_mean = false;
  for (double lambda : {36.0, 25.0, 50.0}) {
    const auto with = va::estimate_wavelength(cosine_bed(lambda, 1.0), 1.0);
    const auto without = va::estimate_wavelength(cosine_bed(lambda, 1.0), 1.0, raw);
    ASSERT_TRUE(without.peak_found);
    EXPECT_TRUE(without.significant);
    EXPECT_GT(std::abs(without.wavelength_m - lambda), 1.0);
    EXPECT_GT(std::abs(without.wavelength_m - lambda), 2.0 * std::abs(with.wavelength_m - lambda));
  }
}

TEST(Wavelength, HistogramOfSampledPositionsGivesTheWavelength) {
  // Granule positions drawn from h(x) ~ 1 + 0.5 cos(2 pi x / 36) by rejection.
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  va::HorizontalHistogram h(kW, 1.0);
  for (int snapshot = 0; snapshot < 100; ++snapshot) {
    std::vector<double> x;
    while (x.size() < 600) {
      const double c = kW * U(rng);
      if (1.5 * U(rng) < 1.0 + 0.5 * std::cos(2 * kPi * c / 36.0)) x.push_back(c);
    }
    h.add_snapshot(x);
  }
  const auto e = va::estimate_wavelength(h);
  ASSERT_TRUE(e.significant);
  EXPECT_NEAR(e.wavelength_m, 36.0, 1.0);
}

TEST(Wavelength, SubBinInterpolationBeatsTheGrid) {
  // lambda = 30.4 on unit bins: the raw peak bin is 30, the parabola should get closer.
  const auto e = va::estimate_wavelength(cosine_bed(30.4, 1.0), 1.0);
  ASSERT_TRUE(e.peak_found);
  EXPECT_LT(std::abs(e.wavelength_m - 30.4), std::abs(e.peak_bin - 30.4));
}

TEST(Wavelength, FlatBedHasNoPeak) {
  for (bool subtract : {true, false}) {
    va::WavelengthOptions opt;
    opt.subtract_mean = subtract;
    const auto e = va::estimate_wavelength(std::vector<double>(100, 6.0), 1.0, opt);
    EXPECT_FALSE(e.peak_found);
    EXPECT_FALSE(e.significant);
    EXPECT_TRUE(std::isnan(e.wavelength_m));
    EXPECT_TRUE(std::isnan(e.value_or_nan()));
  }
}

TEST(Wavelength, RandomBedsAreFlaggedInsignificant) {
  // White-noise h: any "peak" is a chance fluctuation of C, below z / sqrt(n - j).
  int found = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> N01;
    std::vector<double> h;
    for (int i = 0; i < 100; ++i) h.push_back(6.0 + N01(rng));
    const auto e = va::estimate_wavelength(h, 1.0);
    found += e.peak_found;
    EXPECT_FALSE(e.significant) << "seed " << seed << ": r = " << e.normalized_peak << " > "
                                << e.threshold;
    EXPECT_TRUE(std::isnan(e.value_or_nan()));
  }
  EXPECT_GT(found, 10);  // noise does make local maxima: the significance test matters
}

TEST(Wavelength, MinimumLagSkipsShortRangeStructure) {
  // A strong alternation at 2 bins (packing-like) on top of lambda = 36.
  std::vector<double> h = cosine_bed(36.0, 1.0);
  for (std::size_t i = 0; i < h.size(); ++i) h[i] += (i % 2 == 0 ? 0.3 : -0.3);
  va::WavelengthOptions opt;
  opt.min_lag_bins = 1;
  EXPECT_NEAR(va::estimate_wavelength(h, 1.0, opt).wavelength_m, 2.0, 0.5);
  opt.min_lag_bins = 3;
  // beyond lag 2 the alternation still gives a local max at every even lag...
  EXPECT_NEAR(va::estimate_wavelength(h, 1.0, opt).wavelength_m, 4.0, 0.5);
  // ...so smoothing over it (bins of 2) is how to see the pattern
  std::vector<double> coarse;
  for (std::size_t i = 0; i + 1 < h.size(); i += 2) coarse.push_back(h[i] + h[i + 1]);
  EXPECT_NEAR(va::estimate_wavelength(coarse, 2.0).wavelength_m, 36.0, 2.0);
}

TEST(Wavelength, ReferenceDispersionRelations) {
  const double g = 9.8, d0 = 1.5e-3;
  // deep water at f/2: 2 g / (pi f^2); 10 Hz -> 62.4 mm = 41.6 d0
  EXPECT_NEAR(va::deep_water_wavelength_m(10.0), 2 * g / (kPi * 100.0), 1e-15);
  EXPECT_NEAR(va::deep_water_wavelength_m(10.0) / d0, 41.6, 0.05);
  // omega^2 = g k at omega = pi f
  const double k = 2 * kPi / va::deep_water_wavelength_m(7.0);
  EXPECT_NEAR(g * k, (kPi * 7.0) * (kPi * 7.0), 1e-9);
  // lambda / H = 1 + 1.1 f*^-1.32: at f* = 1 exactly 2.1 H
  const double H = 6 * d0;
  const double f_unit = 1.0 / std::sqrt(H / g);
  EXPECT_NEAR(va::reference_wavelength_m(f_unit, H), 2.1 * H, 1e-15);
  // the default wavelength scene (H ~ 6 d0, 10 Hz): 36-39 d0 (docs/design.md, section 5)
  const double lambda = va::reference_wavelength_m(10.0, H) / d0;
  EXPECT_GT(lambda, 36.0);
  EXPECT_LT(lambda, 39.0);
  // falls as f rises
  EXPECT_LT(va::reference_wavelength_m(20.0, H), va::reference_wavelength_m(10.0, H));
  EXPECT_THROW(va::reference_wavelength_m(0.0, H), std::invalid_argument);
  EXPECT_THROW(va::deep_water_wavelength_m(-1.0), std::invalid_argument);
}
