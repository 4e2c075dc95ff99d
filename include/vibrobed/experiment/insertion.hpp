// Insert-and-wait: the intruder is requested for the scene's insertion time, but the engine
// waits while its spot is occupied, so a study advances until the insertion has happened.
#pragma once

#include <functional>

#include "vibrobed/core/engine.hpp"

namespace vibrobed::experiment {

/// Advances to the scene's intruder.insert_time_s, then in steps of poll_s until the intruder
/// is in, never past end_s. Returns whether it was inserted (engine.intruder_index() set).
bool insert_and_wait(Engine& engine, double end_s, double poll_s = 1e-3);
/// The same, advancing with `advance(t)` instead of engine.advance_to(t) (e.g. to record the
/// vibration's changes on the way: sampling.hpp).
bool insert_and_wait(Engine& engine, double end_s, double poll_s,
                     const std::function<void(double)>& advance);

}  // namespace vibrobed::experiment
