// Running a scene headless and summarising it (`vibrobed run`, text or JSON).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "vibrobed/analysis/csv.hpp"
#include "vibrobed/core/engine.hpp"

namespace vibrobed::experiment {

/// One intruder at the end of a run (`vibrobed run --json`: "intruders").
struct IntruderResult {
  int id = -1;
  double diameter_ratio = 0.0;  ///< d_I / d0 (the engine's disk)
  double mass_ratio = 0.0;      ///< m_I / m0
  bool present = false;         ///< in the bed at the end (false: never inserted, or removed)
  double inserted_at_s = -1.0;  ///< -1: never inserted
  /// The final state (NaN unless present).
  double x_m = 0.0, x_unwrapped_m = 0.0, y_m = 0.0, vx_mps = 0.0, vy_mps = 0.0, omega_radps = 0.0;
  /// Mean of y - d_I / 2 over the samples at output.intruder_rate_hz after the insertion
  /// (NaN without samples).
  double mean_bottom_height_m = 0.0;
  long bottom_samples = 0;
};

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
  std::vector<IntruderResult> intruders;  ///< every intruder requested, by id
  VibrationState vibration;               ///< at the end

  double real_time_factor() const { return wall_time_s > 0 ? sim_time_s / wall_time_s : 0.0; }
  double events_per_wall_second() const {
    return wall_time_s > 0 ? static_cast<double>(stats.events.total()) / wall_time_s : 0.0;
  }
};

/// Runs `scene` for duration_s; never throws CollapseError (it is reported in the summary).
RunSummary run_scene(const Scene& scene, double duration_s);

/// Fills the engine's figures (time, counters, energies, the final intruders and vibration)
/// into `s`. The intruders' mean bottom heights are left as they are (IntruderBottoms).
void fill_from_engine(RunSummary& s, const Engine& engine, double wall_time_s);

/// Accumulates every present intruder's bottom height, one sample per call, for
/// RunSummary::intruders (a run samples at output.intruder_rate_hz).
class IntruderBottoms {
 public:
  void sample(const Engine& engine);
  /// Writes the means into s.intruders (by id; NaN for an intruder without samples).
  void fill(RunSummary& s) const;

 private:
  std::map<int, std::pair<double, long>> sums_;  // id -> (sum, count)
};

/// Runs the scene like run_scene() and makes the frames of Fig. 1 on the way: floor and
/// intruder every 1 / output.intruder_rate_hz, the granules too every snapshot_every_s (0: never),
/// from 0 to duration_s inclusive. Each frame goes to `on_frame(frame, engine)` as it is made
/// (an exception from it ends the run; a watchdog stop ends it with summary.completed = false).
/// `inserted_at_s`: the actual insertion time (it may wait for a free spot), NaN if none. The one
/// frame maker of run_with_trajectory and run_with_trajectory_stream (trajectory.hpp).
RunSummary run_trajectory_frames(
    const Scene& scene, double duration_s, double snapshot_every_s,
    const std::function<void(const analysis::TrajectoryFrame&, const Engine&)>& on_frame,
    double& inserted_at_s);

/// run_trajectory_frames, every frame kept in `frames`.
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
