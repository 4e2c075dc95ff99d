#include "vibrobed/analysis/msd.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "vibrobed/analysis/stats.hpp"

namespace vibrobed::analysis {

namespace {

constexpr double kRelativeSpacingTolerance = 1e-6;

[[noreturn]] void fail(std::size_t trial, const std::string& what) {
  throw std::invalid_argument("mean_square_displacement: trial " + std::to_string(trial) + ": " +
                              what);
}

}  // namespace

double sample_period_s(const std::vector<Trajectory>& trials) {
  if (trials.empty()) throw std::invalid_argument("mean_square_displacement: no trials");
  double dt = std::numeric_limits<double>::quiet_NaN();
  for (const Trajectory& tr : trials) {
    if (tr.size() >= 2) {
      dt = tr[1].t_s - tr[0].t_s;
      break;
    }
  }
  if (!std::isnan(dt) && !(dt > 0.0 && std::isfinite(dt))) {
    throw std::invalid_argument("mean_square_displacement: sample period " + std::to_string(dt) +
                                " s is not positive");
  }
  const double tol = kRelativeSpacingTolerance * dt;
  const double t0_ref = trials.front().empty() ? 0.0 : trials.front().front().t_s;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const Trajectory& tr = trials[i];
    if (tr.empty()) fail(i, "has no samples");
    for (std::size_t n = 0; n < tr.size(); ++n) {
      if (!std::isfinite(tr[n].t_s) || !std::isfinite(tr[n].x_m)) {
        fail(i, "sample " + std::to_string(n) + " is not finite");
      }
      if (n > 0 && !(std::abs(tr[n].t_s - tr[n - 1].t_s - dt) <= tol)) {
        fail(i, "sample spacing " + std::to_string(tr[n].t_s - tr[n - 1].t_s) + " s at sample " +
                    std::to_string(n) + " differs from the ensemble's period " +
                    std::to_string(dt) + " s");
      }
    }
    if (!std::isnan(dt) && !(std::abs(tr.front().t_s - t0_ref) < dt)) {
      fail(i, "first sample at t = " + std::to_string(tr.front().t_s) +
                  " s is more than one period from trial 0's (" + std::to_string(t0_ref) +
                  " s); times must be since insertion");
    }
  }
  return dt;
}

MsdCurve mean_square_displacement(const std::vector<Trajectory>& trials) {
  sample_period_s(trials);  // validates
  std::size_t length = 0;
  for (const Trajectory& tr : trials) length = std::max(length, tr.size());

  MsdCurve curve;
  curve.t_s.reserve(length);
  curve.msd_m2.reserve(length);
  curve.stderr_m2.reserve(length);
  curve.count.reserve(length);
  for (std::size_t n = 0; n < length; ++n) {
    RunningStats t, sq;
    for (const Trajectory& tr : trials) {
      if (n >= tr.size()) continue;
      const double dx = tr[n].x_m - tr.front().x_m;
      t.add(tr[n].t_s);
      sq.add(dx * dx);
    }
    curve.t_s.push_back(t.mean());
    curve.msd_m2.push_back(sq.mean());
    curve.stderr_m2.push_back(sq.standard_error());
    curve.count.push_back(static_cast<int>(sq.count()));
  }
  return curve;
}

}  // namespace vibrobed::analysis
