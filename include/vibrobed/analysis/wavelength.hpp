// Pattern wavelength from the granules' horizontal distribution h(x) and its autocorrelation
// (paper Eq. 7), and two order-of-magnitude reference dispersion relations.
#pragma once

#include <vector>

namespace vibrobed::analysis {

/// h(x): histogram of horizontal positions over [0, W), accumulated over many snapshots.
class HorizontalHistogram {
 public:
  /// bins = round(W / bin_width) (at least 1); the actual bin width is W / bins.
  /// Throws std::invalid_argument unless 0 < bin_width <= W.
  HorizontalHistogram(double width_m, double bin_width_m);

  /// Count one position; positions outside [0, W) (or NaN) are not binned but counted in
  /// out_of_range(). Returns whether it was binned.
  bool add(double x_m);
  /// Count every position of one snapshot and the snapshot itself.
  void add_snapshot(const std::vector<double>& x_m);

  double width_m() const { return width_m_; }
  double bin_width_m() const { return bin_width_m_; }
  std::size_t bins() const { return counts_.size(); }
  double bin_center_m(std::size_t i) const { return (static_cast<double>(i) + 0.5) * bin_width_m_; }
  const std::vector<double>& counts() const { return counts_; }
  /// counts / (binned positions * bin width): a probability density over [0, W), 1/m;
  /// all zeros when nothing is binned.
  std::vector<double> density() const;
  double total() const { return total_; }
  int snapshots() const { return snapshots_; }
  long out_of_range() const { return out_of_range_; }

 private:
  double width_m_;
  double bin_width_m_;
  std::vector<double> counts_;
  double total_ = 0.0;
  int snapshots_ = 0;
  long out_of_range_ = 0;
};

/// Eq. 7 on the bin grid: C(j) = (n - j)^-1 sum_{i=0}^{n-1-j} g_i g_{i+j}, j = 0 .. n-1 (lag
/// j * bin width), the discrete form of (W - l)^-1 int_0^{W-l} h(x) h(x+l) dx. With
/// subtract_mean (recommended), g = h - mean(h): C is then the autocovariance, C(0) the
/// variance of h, and a uniform bed gives C = 0 beyond noise. Without it, g = h and every lag
/// carries the constant mean(h)^2 (plus edge terms of order mean * amplitude * lambda/(W-l)),
/// which buries the pattern: a uniform bed gives a flat C whose "peaks" are meaningless.
std::vector<double> autocorrelation(const std::vector<double>& h, bool subtract_mean = true);

struct WavelengthOptions {
  bool subtract_mean = true;       ///< see autocorrelation()
  int min_lag_bins = 2;            ///< ignore lags below this (packing order, noise at tiny lags)
  double max_lag_fraction = 0.75;  ///< search lags up to this fraction of W (few terms beyond)
  /// A peak is significant when its normalised height r = (C(j) - c) / var(h) exceeds
  /// z / sqrt(n - j): c = 0 with subtract_mean, mean(h)^2 without; var(h) the population
  /// variance. z / sqrt(n - j) is z standard deviations of the sample autocorrelation of
  /// white noise (uncorrelated bins) at lag j, so z = 3 flags chance peaks of a structureless
  /// h about 0.1 % of the time (more if neighbouring bins are correlated).
  double significance_z = 3.0;
};

struct WavelengthEstimate {
  bool peak_found = false;          ///< a first maximum after the first minimum exists
  bool significant = false;         ///< peak_found and r > threshold
  double wavelength_m = 0.0;        ///< parabola-interpolated lag of that peak; NaN if none found
  int peak_bin = -1;                ///< lag index of the peak sample; -1 if none
  double normalized_peak = 0.0;     ///< r (NaN if none found or var(h) = 0)
  double threshold = 0.0;           ///< z / sqrt(n - peak_bin) (NaN if none found)
  std::vector<double> correlation;  ///< C(j), j = 0 .. n-1

  /// wavelength_m when significant, NaN otherwise.
  double value_or_nan() const;
};

/// The wavelength: the first local maximum of C at lag >= min_lag_bins that follows C's first
/// local minimum there (so C really rises again after falling), refined to sub-bin accuracy by
/// a parabola through the peak and its neighbours. Plateaus count as one extremum. A flat h
/// (var 0, or C without strict rises) has no peak.
/// Accuracy: Eq. 7 itself is biased in a finite aperiodic box. For h = 1 + a cos(2 pi x/lambda)
/// its peak sits at lambda + eps, eps = -(1 + cos(4 pi W/lambda)) lambda^2 / (8 pi^2 (W -
/// lambda)) (first order; up to -1.27 for lambda = 50 in W = 100), and without subtract_mean
/// the peak moves ~10 times further (about -10 % for lambda = 25..50 in W = 100). The search
/// finds Eq. 7's peak to about 0.1 bin (tests).
WavelengthEstimate estimate_wavelength(const std::vector<double>& h, double bin_width_m,
                                       const WavelengthOptions& options = {});
WavelengthEstimate estimate_wavelength(const HorizontalHistogram& h,
                                       const WavelengthOptions& options = {});

/// Standard gravity of the paper, m/s^2.
constexpr double kGravity_mps2 = 9.8;

/// Order-of-magnitude reference only: the dispersion relation of vibrated granular layers
/// as usually quoted from Umbanhowar and Swinney's 3D experiments, lambda / H = 1.0 + 1.1
/// f*^-1.32 with f* = f sqrt(H / g), H the layer depth. docs/design.md (section 5): the form is from memory
/// (not verified against the source) and the paper's 2D simulations are not 3D experiments.
double reference_wavelength_m(double f_hz, double layer_depth_m, double g_mps2 = kGravity_mps2);

/// Order-of-magnitude reference only: deep-water gravity wave at the bed's response frequency
/// f/2 (omega^2 = g k with omega = pi f): lambda = 2 g / (pi f^2).
double deep_water_wavelength_m(double f_hz, double g_mps2 = kGravity_mps2);

}  // namespace vibrobed::analysis
