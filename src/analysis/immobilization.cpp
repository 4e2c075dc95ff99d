#include "vibrobed/analysis/immobilization.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>

namespace vibrobed::analysis {

Excursion hold_excursion(const Trajectory& traj, const HoldWindow& w) {
  if (!(std::isfinite(w.start_s) && std::isfinite(w.end_s) && std::isfinite(w.ref_s) &&
        w.start_s >= 0.0 && w.ref_s > 0.0 && w.start_s + w.ref_s <= w.end_s))
    throw std::invalid_argument("hold window: need 0 <= start < start + ref <= end, got start " +
                                std::to_string(w.start_s) + " s, ref " + std::to_string(w.ref_s) +
                                " s, end " + std::to_string(w.end_s) + " s");
  if (traj.size() < 2) throw std::invalid_argument("hold window: trajectory has < 2 samples");
  for (const TrajectorySample& s : traj)
    if (!std::isfinite(s.t_s) || !std::isfinite(s.x_m))
      throw std::invalid_argument("hold window: a sample is not finite");
  const double dt = traj[1].t_s - traj[0].t_s;
  // Covering: a sample within one spacing of each end (samples are at a fixed rate).
  const double slack = 1.0001 * std::abs(dt) + 1e-12;
  if (traj.front().t_s > w.start_s + slack || traj.back().t_s < w.end_s - slack)
    throw std::invalid_argument("hold window: the trajectory covers [" +
                                std::to_string(traj.front().t_s) + ", " +
                                std::to_string(traj.back().t_s) + "] s, not the hold [" +
                                std::to_string(w.start_s) + ", " + std::to_string(w.end_s) + "] s");
  // Samples on a window's edge belong to it (times are i * dt, rounded).
  const double eps = 1e-6 * std::abs(dt) + 1e-15;
  double sum = 0.0;
  int n = 0;
  for (const TrajectorySample& s : traj)
    if (s.t_s >= w.start_s - eps && s.t_s <= w.start_s + w.ref_s + eps) {
      sum += s.x_m;
      ++n;
    }
  if (n == 0) throw std::invalid_argument("hold window: no sample in the reference window");
  Excursion e;
  e.x_ref_m = sum / n;
  double first = std::numeric_limits<double>::quiet_NaN(), last = first;
  for (const TrajectorySample& s : traj) {
    if (s.t_s < w.start_s - eps || s.t_s > w.end_s + eps) continue;
    if (std::isnan(first)) first = s.x_m;
    last = s.x_m;
    e.max_excursion_m = std::max(e.max_excursion_m, std::abs(s.x_m - e.x_ref_m));
  }
  e.net_displacement_m = last - first;
  return e;
}

std::pair<double, double> wilson_interval(int k, int n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(k) / n, z2 = z * z;
  const double centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / (1.0 + z2 / n);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

ImmobileFraction immobile_fraction(const std::vector<Excursion>& excursions, double half_width_m) {
  ImmobileFraction r;
  r.trials = static_cast<int>(excursions.size());
  std::vector<double> ex;
  for (const Excursion& e : excursions) {
    ex.push_back(e.max_excursion_m);
    if (e.max_excursion_m <= half_width_m) ++r.immobilized;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.fraction = r.trials > 0 ? static_cast<double>(r.immobilized) / r.trials : nan;
  std::tie(r.lo95, r.hi95) = wilson_interval(r.immobilized, r.trials);
  if (ex.empty()) {
    r.median_excursion_m = nan;
  } else {
    std::sort(ex.begin(), ex.end());
    const std::size_t m = ex.size() / 2;
    r.median_excursion_m = ex.size() % 2 ? ex[m] : 0.5 * (ex[m - 1] + ex[m]);
  }
  return r;
}

}  // namespace vibrobed::analysis
