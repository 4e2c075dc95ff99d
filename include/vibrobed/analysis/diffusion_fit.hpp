// Horizontal self-diffusion coefficient from the ensemble MSD (paper Eq. 2): an OLS line
// MSD = 2 D t + b on a time window (the paper: the last 1.2 s of a 1.4 s life), with D's
// standard error over trials by bootstrap.
#pragma once

#include <cstdint>
#include <vector>

#include "vibrobed/analysis/msd.hpp"

namespace vibrobed::analysis {

/// The paper's fit window, s since insertion: [0.2, 1.4].
constexpr double kPaperFitStart_s = 0.2;
constexpr double kPaperFitEnd_s = 1.4;
constexpr int kDefaultBootstrapResamples = 1000;

struct DiffusionFit {
  double D_m2ps = 0.0;        ///< slope / 2, m^2/s
  double slope_m2ps = 0.0;    ///< of the OLS line, m^2/s
  double intercept_m2 = 0.0;  ///< of the OLS line at t = 0, m^2
  double intercept_stderr_m2 = 0.0;
  /// OLS standard error of D (slope_stderr / 2). The MSD points are strongly correlated
  /// (each is a running sum), so this UNDERESTIMATES the real uncertainty; use the bootstrap.
  double D_fit_stderr_m2ps = 0.0;
  /// Standard deviation of D over bootstrap resamples of the trials; NaN when not computed
  /// (fit of a bare curve) or fewer than 2 trials.
  double D_bootstrap_stderr_m2ps = 0.0;
  double r_squared = 0.0;
  int points = 0;  ///< MSD samples in the window
  int trials = 0;  ///< trials in the ensemble (0 for a bare curve)
  double t_start_s = 0.0;
  double t_end_s = 0.0;

  /// The bootstrap standard error when available, else the (optimistic) OLS one.
  double stderr_m2ps() const;
};

/// OLS fit of a given MSD curve on the samples with t_start_s <= t <= t_end_s (ends included,
/// to 1e-3 of a sample period). Needs at least 3 samples in the window; no bootstrap
/// (D_bootstrap_stderr_m2ps = NaN, trials = 0). Throws std::invalid_argument.
DiffusionFit fit_diffusion(const MsdCurve& curve, double t_start_s = kPaperFitStart_s,
                           double t_end_s = kPaperFitEnd_s);

/// MSD of the trials, OLS fit on the window, and the bootstrap standard error of D:
/// `resamples` times, draw trials.size() trials with replacement (std::mt19937_64 seeded
/// with `seed`, unbiased integer draws independent of the standard library), recompute the
/// MSD on the window and refit; the standard error is the sample std of those D.
/// Deterministic for a given input and seed. resamples = 0 skips the bootstrap (NaN).
DiffusionFit fit_diffusion(const std::vector<Trajectory>& trials, double t_start_s, double t_end_s,
                           std::uint64_t seed, int resamples = kDefaultBootstrapResamples);

}  // namespace vibrobed::analysis
