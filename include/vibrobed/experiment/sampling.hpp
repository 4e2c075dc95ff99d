// The one sampling schedule of every study: instants from a start time every dt, and the
// stroboscopic variant (a fixed set of phases of a period). Sampling advances the engine to
// each instant in turn, so observables see the exact state at that time.
#pragma once

#include <utility>
#include <vector>

#include "vibrobed/core/engine.hpp"

namespace vibrobed::experiment {

/// Instants from_s + k dt_s, k = 0, 1, ..., up to to_s (included when include_end and it
/// falls on the grid, within 1e-9 dt). Throws std::invalid_argument for a dt that is not
/// positive and finite, for to_s < from_s, or for more than kMaxSamples instants.
class SampleSchedule {
 public:
  static constexpr long kMaxSamples = 1'000'000'000;
  SampleSchedule(double from_s, double to_s, double dt_s, bool include_end = true);
  long count() const { return count_; }
  double at(long k) const { return from_s_ + static_cast<double>(k) * dt_s_; }
  double dt_s() const { return dt_s_; }

 private:
  double from_s_, dt_s_;
  long count_;
};

/// An instant with a tag (which accumulator it feeds: a stroboscopic phase, a kind of frame).
struct TaggedInstant {
  double t_s = 0.0;
  int tag = 0;
};

/// Stroboscopic instants in [from_s, to_s): from the first multiple of period_s at or after
/// from_s, phases k = 0 .. phases-1 at t = n period + k period / phases. Tag = k.
std::vector<TaggedInstant> stroboscopic_instants(double from_s, double to_s, double period_s,
                                                 int phases);

/// The instants of `schedule`, tagged `tag`.
std::vector<TaggedInstant> tagged(const SampleSchedule& schedule, int tag);

/// Both lists in time order (stable: equal times keep a's before b's).
std::vector<TaggedInstant> merge(std::vector<TaggedInstant> a, const std::vector<TaggedInstant>& b);

/// Union of two grids; instants closer than 1e-9 s are one, marked when either is a mark.
/// Returns (t, marked) in time order.
std::vector<std::pair<double, bool>> merge_marked(const SampleSchedule& every,
                                                  const SampleSchedule& marks);

/// Advances `engine` to t_s (>= time()) like Engine::advance_to (the same events in the same
/// order, so the trajectory is bit for bit the same), and appends one (t, vibration()) to
/// `log` at the simulated time of every change of vibration().changes on the way. A `log`
/// that is empty first gets the state at time() (the start).
void advance_recording_vibration(Engine& engine, double t_s,
                                 std::vector<std::pair<double, VibrationState>>& log);

/// Advances `engine` to each instant of `schedule` and calls sample() there.
template <class F>
void sample(Engine& engine, const SampleSchedule& schedule, F&& sample) {
  for (long k = 0; k < schedule.count(); ++k) {
    engine.advance_to(schedule.at(k));
    sample();
  }
}

}  // namespace vibrobed::experiment
