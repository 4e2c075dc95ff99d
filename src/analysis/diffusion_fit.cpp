#include "vibrobed/analysis/diffusion_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "vibrobed/analysis/stats.hpp"

namespace vibrobed::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Indices [first, last] of the curve samples inside the window; throws if fewer than 3.
std::pair<std::size_t, std::size_t> window_indices(const std::vector<double>& t_s, double t_start_s,
                                                   double t_end_s) {
  if (!(t_end_s > t_start_s)) {
    throw std::invalid_argument("fit_diffusion: empty window [" + std::to_string(t_start_s) + ", " +
                                std::to_string(t_end_s) + "] s");
  }
  const double tol = t_s.size() >= 2 ? 1e-3 * std::abs(t_s[1] - t_s[0]) : 0.0;
  std::size_t first = t_s.size(), last = 0, points = 0;
  for (std::size_t n = 0; n < t_s.size(); ++n) {
    if (t_s[n] >= t_start_s - tol && t_s[n] <= t_end_s + tol) {
      first = std::min(first, n);
      last = n;
      ++points;
    }
  }
  if (points < 3) {
    throw std::invalid_argument("fit_diffusion: " + std::to_string(points) +
                                " MSD samples in the window [" + std::to_string(t_start_s) + ", " +
                                std::to_string(t_end_s) + "] s, need at least 3");
  }
  return {first, last};
}

/// OLS line on curve samples [first, last].
DiffusionFit fit_window(const MsdCurve& curve, std::size_t first, std::size_t last,
                        double t_start_s, double t_end_s) {
  const auto begin = static_cast<std::ptrdiff_t>(first),
             end = static_cast<std::ptrdiff_t>(last) + 1;
  const LineFit line =
      fit_line(std::vector<double>(curve.t_s.begin() + begin, curve.t_s.begin() + end),
               std::vector<double>(curve.msd_m2.begin() + begin, curve.msd_m2.begin() + end));
  DiffusionFit fit;
  fit.slope_m2ps = line.slope;
  fit.D_m2ps = 0.5 * line.slope;
  fit.D_fit_stderr_m2ps = 0.5 * line.slope_stderr;
  fit.intercept_m2 = line.intercept;
  fit.intercept_stderr_m2 = line.intercept_stderr;
  fit.r_squared = line.r_squared;
  fit.points = line.n;
  fit.D_bootstrap_stderr_m2ps = kNaN;
  fit.t_start_s = t_start_s;
  fit.t_end_s = t_end_s;
  return fit;
}

/// Uniform integer in [0, n), unbiased (rejection), the same on every standard library.
std::size_t draw_index(std::mt19937_64& rng, std::size_t n) {
  const auto range = static_cast<std::uint64_t>(n);
  const std::uint64_t threshold = (0 - range) % range;  // 2^64 mod n
  for (;;) {
    const std::uint64_t r = rng();
    if (r >= threshold) return static_cast<std::size_t>(r % range);
  }
}

}  // namespace

double DiffusionFit::stderr_m2ps() const {
  return std::isfinite(D_bootstrap_stderr_m2ps) ? D_bootstrap_stderr_m2ps : D_fit_stderr_m2ps;
}

DiffusionFit fit_diffusion(const MsdCurve& curve, double t_start_s, double t_end_s) {
  const auto [first, last] = window_indices(curve.t_s, t_start_s, t_end_s);
  return fit_window(curve, first, last, t_start_s, t_end_s);
}

DiffusionFit fit_diffusion(const std::vector<Trajectory>& trials, double t_start_s, double t_end_s,
                           std::uint64_t seed, int resamples) {
  if (resamples < 0) {
    throw std::invalid_argument("fit_diffusion: resamples = " + std::to_string(resamples) +
                                " must be >= 0");
  }
  const MsdCurve curve = mean_square_displacement(trials);
  const auto [first, last] = window_indices(curve.t_s, t_start_s, t_end_s);
  DiffusionFit fit = fit_window(curve, first, last, t_start_s, t_end_s);
  fit.trials = static_cast<int>(trials.size());
  if (resamples == 0 || trials.size() < 2) return fit;

  // Squared displacements of every trial on the window. Trials are prefixes of the longest
  // one, so trial i covers window points [0, sq[i].size()).
  const std::size_t points = last - first + 1;
  std::vector<std::vector<double>> sq(trials.size());
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const Trajectory& tr = trials[i];
    for (std::size_t n = first; n <= last && n < tr.size(); ++n) {
      const double dx = tr[n].x_m - tr.front().x_m;
      sq[i].push_back(dx * dx);
    }
  }

  std::mt19937_64 rng(seed);
  std::vector<double> sum(points), count(points), t, msd;
  RunningStats D;
  for (int r = 0; r < resamples; ++r) {
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0.0);
    for (std::size_t j = 0; j < trials.size(); ++j) {
      const std::vector<double>& s = sq[draw_index(rng, trials.size())];
      for (std::size_t n = 0; n < s.size(); ++n) {
        sum[n] += s[n];
        count[n] += 1.0;
      }
    }
    t.clear();
    msd.clear();
    for (std::size_t n = 0; n < points; ++n) {
      if (count[n] == 0.0) continue;
      t.push_back(curve.t_s[first + n]);
      msd.push_back(sum[n] / count[n]);
    }
    if (t.size() < 2) continue;  // only short trials drawn: no line on this resample
    D.add(0.5 * fit_line(t, msd).slope);
  }
  fit.D_bootstrap_stderr_m2ps = D.stddev();
  return fit;
}

}  // namespace vibrobed::analysis
