#include "vibrobed/analysis/stroboscopic.hpp"

#include <cmath>
#include <stdexcept>

namespace vibrobed::analysis {

namespace {
std::vector<HorizontalHistogram> make_phases(double width_m, double bin_width_m, int phases) {
  if (phases < 1) throw std::invalid_argument("stroboscopic h(x): need at least 1 phase");
  return std::vector<HorizontalHistogram>(static_cast<std::size_t>(phases),
                                          HorizontalHistogram(width_m, bin_width_m));
}
}  // namespace

StroboscopicHistogram::StroboscopicHistogram(double width_m, double bin_width_m, int phases)
    : phase_(make_phases(width_m, bin_width_m, phases)) {}

void StroboscopicHistogram::add_snapshot(int phase, const std::vector<double>& x_m) {
  if (phase < 0 || phase >= phases())
    throw std::out_of_range("stroboscopic h(x): phase index out of range");
  phase_[static_cast<std::size_t>(phase)].add_snapshot(x_m);
}

StroboscopicHistogram::Choice StroboscopicHistogram::best(const WavelengthOptions& options) const {
  Choice c;
  bool best_sig = false;
  double best_r = -1e300;
  for (int k = 0; k < phases(); ++k) {
    const WavelengthEstimate e = estimate_wavelength(phase(k), options);
    c.phase_wavelength_m.push_back(e.value_or_nan());
    if (!e.peak_found || !std::isfinite(e.normalized_peak)) continue;
    const bool better =
        (e.significant && !best_sig) || (e.significant == best_sig && e.normalized_peak > best_r);
    if (better) {
      c.phase = k;
      best_sig = e.significant;
      best_r = e.normalized_peak;
    }
  }
  const int shown = c.phase >= 0 ? c.phase : 0;
  c.estimate = estimate_wavelength(phase(shown), options);
  c.density = phase(shown).density();
  c.snapshots = phase(shown).snapshots();
  return c;
}

}  // namespace vibrobed::analysis
