#include "vibrobed/experiment/insertion.hpp"

#include <algorithm>

namespace vibrobed::experiment {

bool insert_and_wait(Engine& engine, double end_s, double poll_s) {
  return insert_and_wait(engine, end_s, poll_s, [&engine](double t) { engine.advance_to(t); });
}

bool insert_and_wait(Engine& engine, double end_s, double poll_s,
                     const std::function<void(double)>& advance) {
  const std::vector<IntruderSpec>& list = engine.scene().intruders;
  if (list.empty() && engine.intruders().empty()) return false;
  const double t0 = list.empty() ? engine.time() : list.front().insert_time_s;
  advance(std::min(std::max(t0, engine.time()), end_s));
  while (!engine.intruder_index() && engine.time() < end_s)
    advance(std::min(engine.time() + poll_s, end_s));
  return engine.intruder_index().has_value();
}

}  // namespace vibrobed::experiment
