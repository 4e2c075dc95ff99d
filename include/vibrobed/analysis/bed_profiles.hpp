// Vertical profiles of a vibrated bed: the number density n(y) and the granular temperature
// T(y), time averaged over snapshots. T is the velocity variance about the phase-resolved mean
// flow (the floor drives the bed periodically, so the mean velocity at height y depends on the
// floor's phase; subtracting one mean over all phases would count the driven flow as heat).
#pragma once

#include <vector>

namespace vibrobed::analysis {

/// Sums per (y bin, floor phase bin): count, sums and sums of squares of vx and vy.
class BedProfileAccumulator {
 public:
  static constexpr int kDefaultPhaseBins = 20;
  /// y bins [b, b + 1) d0 above the mean floor for b = bin_min .. bin_min + bins - 1.
  /// Throws std::invalid_argument unless bins >= 1 and phase_bins >= 1.
  BedProfileAccumulator(int bin_min, int bins, int phase_bins = kDefaultPhaseBins);

  /// Starts a snapshot (the density is per snapshot).
  void begin_snapshot() { ++snapshots_; }
  /// One disk of the current snapshot: floor phase in [0, 1) (f t mod 1), height in d0 above
  /// the mean floor, velocity [m/s]. Heights outside the bins count in above() only.
  void add(double phase, double y_d0, double vx_mps, double vy_mps);

  int bin_min() const { return bin_min_; }
  int bins() const { return bins_; }
  int phase_bins() const { return phase_bins_; }
  long snapshots() const { return snapshots_; }
  long above() const { return above_; }
  double mean_height_d0() const;  ///< of every position added (binned or not); NaN if none

  // Sums of cell (y bin b, phase bin p), index b * phase_bins + p.
  const std::vector<double>& n() const { return n_; }
  const std::vector<double>& sx() const { return sx_; }
  const std::vector<double>& sy() const { return sy_; }
  const std::vector<double>& sxx() const { return sxx_; }
  const std::vector<double>& syy() const { return syy_; }

 private:
  int bin_min_, bins_, phase_bins_;
  std::vector<double> n_, sx_, sy_, sxx_, syy_;
  double y_sum_d0_ = 0.0, count_ = 0.0;
  long snapshots_ = 0, above_ = 0;
};

struct BedProfile {
  std::vector<double> n;  ///< number density per d0^2 (mean over snapshots), per y bin
  std::vector<double> T;  ///< (var vx + var vy) / 2 about the phase-resolved mean [m^2/s^2]; NaN
                          ///< where a bin has no degree of freedom
  double T_bed = 0.0;     ///< density-weighted mean of T (NaN when no bin has one)
  double h_cm_d0 = 0.0;   ///< mean height of the granules above the mean floor [d0]
};

/// The profiles of a box `width_d0` wide.
BedProfile bed_profile(const BedProfileAccumulator& acc, double width_d0);

}  // namespace vibrobed::analysis
