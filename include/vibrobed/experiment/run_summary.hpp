// Running a scene headless and summarising it (`vibrobed run`, text or JSON).
#pragma once

#include <string>
#include <vector>

#include "vibrobed/analysis/csv.hpp"
#include "vibrobed/core/engine.hpp"

namespace vibrobed::experiment {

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

/// Runs the scene like run_scene() and records the frames of Fig. 1 on the way: floor and
/// intruder every 1 / output.intruder_rate_hz, the granules too every snapshot_every_s (0: never),
/// from 0 to duration_s inclusive. `inserted_at_s`: the actual insertion time (it may wait for a
/// free spot), NaN if none.
RunSummary run_with_trajectory(const Scene& scene, double duration_s, double snapshot_every_s,
                               std::vector<analysis::TrajectoryFrame>& frames,
                               double& inserted_at_s);

/// A run with the engine's invariants checked every check_every_s simulated seconds.
struct CheckedRun {
  RunSummary summary;
  InvariantReport worst;  ///< merged over every check
  int checks = 0;
  double tolerance_m = 0.0;  ///< 1e-9 d0
  bool ok = true;            ///< no check exceeded the tolerance
};
/// Prints the first violation (time and figures) to stderr when it happens.
CheckedRun run_with_checks(const Scene& scene, double duration_s, double check_every_s);

std::string to_text(const RunSummary& s);
std::string to_json(const RunSummary& s);

}  // namespace vibrobed::experiment
