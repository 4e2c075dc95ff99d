// Running a scene headless and summarising it (shared by `run`, `tradeoff` and benchmarks).
#pragma once

#include <string>
#include <vector>

#include "vibrobed/core/engine.hpp"

namespace vibrobed::cli {

struct RunSummary {
  std::string scene_name;
  std::uint64_t seed = 0;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  bool completed = true;  ///< false when the watchdog stopped the run
  std::string error;      ///< the watchdog's report
  RunStats stats;
  double kinetic_energy_J = 0.0;
  double energy_balance_error_J = 0.0;
  std::size_t num_disks = 0;

  double real_time_factor() const { return wall_time_s > 0 ? sim_time_s / wall_time_s : 0.0; }
  double events_per_wall_second() const {
    return wall_time_s > 0 ? static_cast<double>(stats.events.total()) / wall_time_s : 0.0;
  }
};

/// Runs `scene` for duration_s; never throws CollapseError (it is reported in the summary).
RunSummary run_scene(const Scene& scene, double duration_s);

/// Fills the engine's figures (time, counters, energies) into `s`.
void fill_from_engine(RunSummary& s, const Engine& engine, double wall_time_s);

/// "1,2,4,8" -> {1, 2, 4, 8}: positive finite numbers, else std::invalid_argument naming the
/// option ("--masses: 'x' is not a positive number ...").
std::vector<double> parse_list(const std::string& text, const std::string& option);

std::string to_text(const RunSummary& s);
std::string to_json(const RunSummary& s);

}  // namespace vibrobed::cli
