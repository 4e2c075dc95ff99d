// Stroboscopic h(x): the bed responds at f/2 (the period-doubled standing wave of Eq. 1), so a
// plain time average of h(x) cancels the pattern's fundamental and can leave lambda/2. Instead,
// one histogram per phase of the pattern period 2/f, each fed only at its phase; the phase whose
// autocorrelation peak is the most significant is reported.
#pragma once

#include <vector>

#include "vibrobed/analysis/wavelength.hpp"

namespace vibrobed::analysis {

class StroboscopicHistogram {
 public:
  /// `phases` histograms over [0, W) (see HorizontalHistogram). Throws std::invalid_argument
  /// unless phases >= 1 (and for a bad bin width).
  StroboscopicHistogram(double width_m, double bin_width_m, int phases);

  /// One snapshot taken at phase k (0 <= k < phases).
  void add_snapshot(int phase, const std::vector<double>& x_m);

  int phases() const { return static_cast<int>(phase_.size()); }
  const HorizontalHistogram& phase(int k) const { return phase_.at(static_cast<std::size_t>(k)); }

  struct Choice {
    int phase = -1;                          ///< the reported phase; -1 when no phase has a peak
    WavelengthEstimate estimate;             ///< of that phase (of phase 0 when none has a peak)
    std::vector<double> density;             ///< h(x) of that phase (of phase 0 when none)
    int snapshots = 0;                       ///< of that phase
    std::vector<double> phase_wavelength_m;  ///< per phase: the value, NaN when not significant
  };
  /// The phase with a significant peak of the greatest normalised height r (else the highest
  /// peak found).
  Choice best(const WavelengthOptions& options = {}) const;

 private:
  std::vector<HorizontalHistogram> phase_;
};

}  // namespace vibrobed::analysis
