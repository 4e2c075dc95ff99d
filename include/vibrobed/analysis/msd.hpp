// Ensemble mean square displacement of the intruder, <(x(t) - x(0))^2> (paper Fig. 2, Eq. 2).
#pragma once

#include <vector>

namespace vibrobed::analysis {

/// One sample of an intruder's horizontal position.
struct TrajectorySample {
  double t_s = 0.0;  ///< time since the intruder's (actual) insertion, s
  double x_m = 0.0;  ///< UNWRAPPED horizontal position, m (x + image_x * W in a periodic box)
};

/// One trial: samples at a fixed rate, in time order. The first sample is the reference x(0).
using Trajectory = std::vector<TrajectorySample>;

/// MSD(t) of an ensemble, one entry per sample index n (lag n * dt).
struct MsdCurve {
  std::vector<double> t_s;        ///< mean over contributing trials of their t at index n, s
  std::vector<double> msd_m2;     ///< <(x_n - x_0)^2> over the trials that reach index n, m^2
  std::vector<double> stderr_m2;  ///< standard error of that mean (sample std / sqrt(count));
                                  ///< NaN where count < 2
  std::vector<int> count;         ///< number of trials contributing at index n
};

/// Ensemble MSD of trajectories sampled at one common fixed rate. Trials may have different
/// lengths: index n averages over the trials that have a sample n (count[n]), so the curve is
/// as long as the longest trial. Validation (std::invalid_argument, naming the trial):
/// at least one trial, no empty trial, finite values, uniform sample spacing within each trial
/// (to 1e-6 relative), the same spacing in every trial, and first-sample times that agree to
/// within one sample period (all times are since insertion, not absolute).
MsdCurve mean_square_displacement(const std::vector<Trajectory>& trials);

/// The common sample period of the ensemble, s (the first spacing of the first trial with two
/// or more samples; NaN if every trial has a single sample). Same validation as above.
double sample_period_s(const std::vector<Trajectory>& trials);

}  // namespace vibrobed::analysis
