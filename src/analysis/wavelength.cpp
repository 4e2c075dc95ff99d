#include "vibrobed/analysis/wavelength.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "vibrobed/analysis/stats.hpp"

namespace vibrobed::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;
}  // namespace

HorizontalHistogram::HorizontalHistogram(double width_m, double bin_width_m) : width_m_(width_m) {
  if (!(width_m > 0.0 && std::isfinite(width_m)) || !(bin_width_m > 0.0) ||
      !(bin_width_m <= width_m)) {
    throw std::invalid_argument("HorizontalHistogram: need 0 < bin width (" +
                                std::to_string(bin_width_m) + " m) <= W (" +
                                std::to_string(width_m) + " m)");
  }
  const auto bins = static_cast<std::size_t>(std::max(1.0, std::round(width_m / bin_width_m)));
  bin_width_m_ = width_m / static_cast<double>(bins);
  counts_.assign(bins, 0.0);
}

bool HorizontalHistogram::add(double x_m) {
  if (!(x_m >= 0.0 && x_m < width_m_)) {
    ++out_of_range_;
    return false;
  }
  const auto i = std::min(static_cast<std::size_t>(x_m / bin_width_m_), counts_.size() - 1);
  counts_[i] += 1.0;
  total_ += 1.0;
  return true;
}

void HorizontalHistogram::add_snapshot(const std::vector<double>& x_m) {
  for (double x : x_m) add(x);
  ++snapshots_;
}

std::vector<double> HorizontalHistogram::density() const {
  std::vector<double> d(counts_.size(), 0.0);
  if (total_ == 0.0) return d;
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = counts_[i] / (total_ * bin_width_m_);
  return d;
}

std::vector<double> autocorrelation(const std::vector<double>& h, bool subtract_mean) {
  const std::size_t n = h.size();
  std::vector<double> g = h;
  if (subtract_mean && n > 0) {
    const double m = mean(h);
    for (double& v : g) v -= m;
  }
  std::vector<double> C(n, 0.0);
  for (std::size_t j = 0; j < n; ++j) {
    double s = 0.0;
    for (std::size_t i = 0; i + j < n; ++i) s += g[i] * g[i + j];
    C[j] = s / static_cast<double>(n - j);
  }
  return C;
}

double WavelengthEstimate::value_or_nan() const {
  return significant ? wavelength_m : kNaN;
}

WavelengthEstimate estimate_wavelength(const std::vector<double>& h, double bin_width_m,
                                       const WavelengthOptions& options) {
  if (!(bin_width_m > 0.0)) {
    throw std::invalid_argument("estimate_wavelength: bin width " + std::to_string(bin_width_m) +
                                " m must be positive");
  }
  if (options.min_lag_bins < 1) {
    throw std::invalid_argument("estimate_wavelength: min_lag_bins = " +
                                std::to_string(options.min_lag_bins) + " must be >= 1");
  }
  WavelengthEstimate est;
  est.wavelength_m = kNaN;
  est.normalized_peak = kNaN;
  est.threshold = kNaN;
  est.correlation = autocorrelation(h, options.subtract_mean);
  const std::vector<double>& C = est.correlation;
  const auto n = static_cast<long>(h.size());
  if (n < 3) return est;

  RunningStats s;
  for (double v : h) s.add(v);
  const double h_mean = s.mean();
  const double var = s.variance() * static_cast<double>(n - 1) / static_cast<double>(n);
  if (!(var > 0.0)) return est;  // flat h: no pattern

  const long j_max =
      std::min(n - 1, static_cast<long>(options.max_lag_fraction * static_cast<double>(n)));
  long j = options.min_lag_bins;
  if (j >= j_max) return est;
  while (j < j_max && C[j + 1] <= C[j]) ++j;  // down to the first minimum
  if (j >= j_max) return est;
  while (j < j_max && C[j + 1] >= C[j]) ++j;  // up to the next maximum
  if (j >= j_max) return est;                 // still rising at the end of the search

  const double left = C[j - 1], mid = C[j], right = C[j + 1];
  const double curvature = left - 2.0 * mid + right;
  const double offset =
      curvature < 0.0 ? std::clamp(0.5 * (left - right) / curvature, -0.5, 0.5) : 0.0;

  est.peak_found = true;
  est.peak_bin = static_cast<int>(j);
  est.wavelength_m = (static_cast<double>(j) + offset) * bin_width_m;
  const double baseline = options.subtract_mean ? 0.0 : h_mean * h_mean;
  est.normalized_peak = (mid - baseline) / var;
  est.threshold = options.significance_z / std::sqrt(static_cast<double>(n - j));
  est.significant = est.normalized_peak > est.threshold;
  return est;
}

WavelengthEstimate estimate_wavelength(const HorizontalHistogram& h,
                                       const WavelengthOptions& options) {
  return estimate_wavelength(h.counts(), h.bin_width_m(), options);
}

double reference_wavelength_m(double f_hz, double layer_depth_m, double g_mps2) {
  if (!(f_hz > 0.0) || !(layer_depth_m > 0.0) || !(g_mps2 > 0.0)) {
    throw std::invalid_argument("reference_wavelength_m: f, H and g must be positive");
  }
  const double f_star = f_hz * std::sqrt(layer_depth_m / g_mps2);
  return layer_depth_m * (1.0 + 1.1 * std::pow(f_star, -1.32));
}

double deep_water_wavelength_m(double f_hz, double g_mps2) {
  if (!(f_hz > 0.0) || !(g_mps2 > 0.0)) {
    throw std::invalid_argument("deep_water_wavelength_m: f and g must be positive");
  }
  return 2.0 * g_mps2 / (kPi * f_hz * f_hz);
}

}  // namespace vibrobed::analysis
