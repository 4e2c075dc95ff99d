#include "vibrobed/analysis/bed_profiles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace vibrobed::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

BedProfileAccumulator::BedProfileAccumulator(int bin_min, int bins, int phase_bins)
    : bin_min_(bin_min), bins_(bins), phase_bins_(phase_bins) {
  if (bins < 1 || phase_bins < 1)
    throw std::invalid_argument("BedProfileAccumulator: need bins >= 1 and phase_bins >= 1");
  const auto size = static_cast<std::size_t>(bins) * static_cast<std::size_t>(phase_bins);
  n_.assign(size, 0.0);
  sx_ = sy_ = sxx_ = syy_ = n_;
}

void BedProfileAccumulator::add(double phase, double y_d0, double vx_mps, double vy_mps) {
  const int ph = std::clamp(static_cast<int>(phase * phase_bins_), 0, phase_bins_ - 1);
  y_sum_d0_ += y_d0;
  count_ += 1.0;
  const double yb = std::floor(y_d0) - bin_min_;
  if (!(yb >= 0.0 && yb < bins_)) {
    ++above_;
    return;
  }
  const auto idx = static_cast<std::size_t>(static_cast<int>(yb) * phase_bins_ + ph);
  n_[idx] += 1.0;
  sx_[idx] += vx_mps;
  sy_[idx] += vy_mps;
  sxx_[idx] += vx_mps * vx_mps;
  syy_[idx] += vy_mps * vy_mps;
}

double BedProfileAccumulator::mean_height_d0() const {
  return count_ > 0 ? y_sum_d0_ / count_ : kNaN;
}

BedProfile bed_profile(const BedProfileAccumulator& p, double width_d0) {
  BedProfile out;
  out.n.assign(static_cast<std::size_t>(p.bins()), 0.0);
  out.T.assign(static_cast<std::size_t>(p.bins()), kNaN);
  double wsum = 0.0, tsum = 0.0;
  for (int b = 0; b < p.bins(); ++b) {
    double count = 0.0, ss = 0.0, dof = 0.0;
    for (int ph = 0; ph < p.phase_bins(); ++ph) {
      const auto i = static_cast<std::size_t>(b * p.phase_bins() + ph);
      const double m = p.n()[i];
      if (m <= 0.0) continue;
      count += m;
      ss += p.sxx()[i] - p.sx()[i] * p.sx()[i] / m + p.syy()[i] - p.sy()[i] * p.sy()[i] / m;
      dof += m - 1.0;
    }
    const auto bi = static_cast<std::size_t>(b);
    out.n[bi] = p.snapshots() > 0 ? count / static_cast<double>(p.snapshots()) / width_d0 : 0.0;
    if (dof > 0.0) {
      out.T[bi] = 0.5 * ss / dof;
      wsum += count;
      tsum += count * out.T[bi];
    }
  }
  out.T_bed = wsum > 0 ? tsum / wsum : kNaN;
  out.h_cm_d0 = p.mean_height_d0();
  return out;
}

}  // namespace vibrobed::analysis
