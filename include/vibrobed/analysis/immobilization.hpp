// Is an intruder held by its trough? The paper's stability criterion in its direct form: an
// intruder stays near one trough when it stays within +-lambda/4 of the trough's position
// (Eq. 9 derives the diffusivity bound from that). Here it is measured per trial, not inferred
// from D: the trough is where the intruder settles, x_ref = its mean x over the first
// reference window of the hold, and the trial counts as immobilized when |x(t) - x_ref| <=
// half_width over the whole hold window.
#pragma once

#include <utility>
#include <vector>

#include "vibrobed/analysis/msd.hpp"

namespace vibrobed::analysis {

struct HoldWindow {
  double start_s = 0.2;  ///< hold starts this long after the insertion [s]
  double end_s = 1.4;    ///< and ends here [s]
  double ref_s = 0.2;    ///< x_ref: mean x over [start_s, start_s + ref_s] (e.g. 2/f, a period
                         ///< of the f/2 pattern) [s]
};

struct Excursion {
  double x_ref_m = 0.0;             ///< the trough: mean unwrapped x over the reference window
  double max_excursion_m = 0.0;     ///< max |x - x_ref| over the hold window
  double net_displacement_m = 0.0;  ///< x(end) - x(start) of the hold window
};

/// The excursion of one trajectory (times since insertion, x unwrapped). Throws
/// std::invalid_argument when the window is not ordered (0 <= start < start + ref <= end),
/// when a value is not finite, or when the trajectory does not cover [start, end] (its samples
/// must reach both ends to within one sample spacing).
Excursion hold_excursion(const Trajectory& traj, const HoldWindow& window);

/// Wilson score interval of a binomial proportion k / n at z standard deviations (1.96: 95 %).
/// n = 0 gives [0, 1].
std::pair<double, double> wilson_interval(int k, int n, double z = 1.96);

struct ImmobileFraction {
  int trials = 0;
  int immobilized = 0;
  double fraction = 0.0;            ///< immobilized / trials (NaN when no trial)
  double lo95 = 0.0, hi95 = 1.0;    ///< Wilson 95 % interval
  double median_excursion_m = 0.0;  ///< NaN when no trial
};

/// Counts the excursions with max_excursion_m <= half_width_m.
ImmobileFraction immobile_fraction(const std::vector<Excursion>& excursions, double half_width_m);

}  // namespace vibrobed::analysis
