#include "vibrobed/experiment/sampling.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vibrobed::experiment {

SampleSchedule::SampleSchedule(double from_s, double to_s, double dt_s, bool include_end)
    : from_s_(from_s), dt_s_(dt_s), count_(0) {
  if (!(std::isfinite(dt_s) && dt_s > 0.0))
    throw std::invalid_argument(
        fmt::format("sampling interval {:g} s: must be positive and finite", dt_s));
  if (!(std::isfinite(from_s) && std::isfinite(to_s) && to_s >= from_s))
    throw std::invalid_argument(
        fmt::format("sampling from {:g} s to {:g} s: need a finite start <= end", from_s, to_s));
  const double n = std::floor((to_s - from_s) / dt_s + 1e-9);
  if (!(n < static_cast<double>(kMaxSamples)))
    throw std::invalid_argument(fmt::format(
        "sampling every {:g} s over {:g} s: {:.3g} instants, more than the allowed {:.0e}", dt_s,
        to_s - from_s, n, static_cast<double>(kMaxSamples)));
  count_ = static_cast<long>(n) + (include_end ? 1 : 0);
}

std::vector<TaggedInstant> stroboscopic_instants(double from_s, double to_s, double period_s,
                                                 int phases) {
  if (!(std::isfinite(period_s) && period_s > 0.0) || phases < 1)
    throw std::invalid_argument(fmt::format(
        "stroboscopic sampling: period {:g} s and {} phases: need period > 0, phases >= 1",
        period_s, phases));
  std::vector<TaggedInstant> out;
  const double t_first = std::ceil(from_s / period_s - 1e-9) * period_s;
  for (long n = 0;; ++n) {
    bool any = false;
    for (int k = 0; k < phases; ++k) {
      const double t = t_first + static_cast<double>(n) * period_s + period_s * k / phases;
      if (t < to_s - 1e-12) {
        out.push_back({t, k});
        any = true;
      }
    }
    if (!any) break;
  }
  return out;
}

std::vector<TaggedInstant> tagged(const SampleSchedule& schedule, int tag) {
  std::vector<TaggedInstant> out;
  out.reserve(static_cast<std::size_t>(schedule.count()));
  for (long k = 0; k < schedule.count(); ++k) out.push_back({schedule.at(k), tag});
  return out;
}

std::vector<TaggedInstant> merge(std::vector<TaggedInstant> a,
                                 const std::vector<TaggedInstant>& b) {
  a.insert(a.end(), b.begin(), b.end());
  std::stable_sort(a.begin(), a.end(),
                   [](const TaggedInstant& x, const TaggedInstant& y) { return x.t_s < y.t_s; });
  return a;
}

std::vector<std::pair<double, bool>> merge_marked(const SampleSchedule& every,
                                                  const SampleSchedule& marks) {
  const std::vector<TaggedInstant> all = merge(tagged(every, 0), tagged(marks, 1));
  std::vector<std::pair<double, bool>> merged;
  for (const TaggedInstant& p : all) {
    if (!merged.empty() && p.t_s - merged.back().first < 1e-9) {
      merged.back().second = merged.back().second || p.tag == 1;
    } else {
      merged.emplace_back(p.t_s, p.tag == 1);
    }
  }
  return merged;
}

void advance_recording_vibration(Engine& engine, double t_s,
                                 std::vector<std::pair<double, VibrationState>>& log) {
  if (log.empty()) log.emplace_back(engine.time(), engine.vibration());
  if (!(t_s >= engine.time())) {
    engine.advance_to(t_s);  // its own checks: NaN throws, the past is ignored
    return;
  }
  std::uint64_t changes = log.back().second.changes;
  while (engine.step(t_s)) {
    const VibrationState v = engine.vibration();
    if (v.changes != changes) {
      changes = v.changes;
      log.emplace_back(engine.time(), v);
    }
  }
  engine.advance_to(t_s);  // no event left before t_s: sets the clock
}

}  // namespace vibrobed::experiment
