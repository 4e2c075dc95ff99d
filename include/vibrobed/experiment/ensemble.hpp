// The one ensemble runner: the paper's intruder study (types d_I/d0 x m_I/m0, trials per type),
// one trajectory file per trial, on local threads, with progress, a failure log and resume.
//
// Distribution: plan_trials() fixes a global order of every trial; a Shard keeps the trials
// whose global index i has i % count == index, so job arrays (--shard i/n) and MPI ranks split
// the same plan without overlap. Every seed comes from the master seed and the trial's
// identity only (seed.hpp), so the split never changes a result.
//
// Record keeping: the folder holds manifest.yaml (manifest.hpp) and is locked while a run works
// on it. EnsembleRunner::finished() is the one place a finished trial is recorded (its file is
// complete there: checksum into the manifest); the failure log (failures.txt: the failures of
// the latest run) is written in EnsembleRunner::failed().
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "vibrobed/core/scene.hpp"
#include "vibrobed/experiment/manifest.hpp"
#include "vibrobed/experiment/trajectory.hpp"

namespace vibrobed::experiment {

struct IntruderType {
  double diameter_ratio = 1.0;  ///< d_I / d0
  double mass_ratio = 1.0;      ///< m_I / m0
};
/// Folder name of a type: "d7_m1".
std::string type_dir(const IntruderType& type);

struct TrialSpec {
  IntruderType type;
  int index = 0;               ///< trial number within its type
  std::size_t global = 0;      ///< position in the plan (what shards split)
  std::uint64_t seed = 0;      ///< trial_seed(master, d, m, index)
  std::filesystem::path file;  ///< relative to the experiment folder: trials/<type>/trial_0000.bag
};

struct EnsembleSpec {
  Scene base;                ///< the scene every trial starts from (intruder type replaced)
  std::string scene_file;    ///< where it came from (recorded in each trial)
  double duration_s = -1.0;  ///< simulated seconds per trial; <= 0: base.duration_s
  std::vector<double> diameters, masses;
  int trials_per_type = 100;
  std::uint64_t master_seed = 1;
  std::string trial_folder = "bags";  ///< below the experiment folder

  /// duration_s, or the scene's when not set.
  double effective_duration_s() const { return duration_s > 0 ? duration_s : base.duration_s; }
};

/// A part of the plan: trials with global index % count == index.
struct Shard {
  int index = 0, count = 1;
  bool contains(std::size_t global) const {
    return static_cast<int>(global % static_cast<std::size_t>(count)) == index;
  }
  /// "i/n" with 0 <= i < n; std::invalid_argument otherwise.
  static Shard parse(const std::string& text);
};

struct RunnerOptions {
  std::filesystem::path out;  ///< the experiment folder
  int jobs = 0;               ///< local threads; 0: all cores
  Shard shard;
  bool progress = true;       ///< the progress line on stderr
  bool wait_for_lock = true;  ///< another run on the folder: wait (true) or refuse (false)
  bool restart = false;       ///< other settings in the folder: move its trials aside, start over
  std::string command_line;   ///< recorded in the manifest

  /// Several processes on one folder (MPI ranks, mpi_team.hpp): only the coordinator locks the
  /// folder, keeps the manifest and writes failures.txt; the others wait for its setup, run
  /// their shard, and hand their finished trials and failures to it at the end. The default
  /// is a team of one.
  struct Team {
    bool coordinator = true;
    /// Collective: every member waits here; true when every member passed true.
    std::function<bool(bool)> all_ok = [](bool ok) { return ok; };
    /// Collective: the coordinator gets every member's text (its own first); others get {}.
    std::function<std::vector<std::string>(const std::string&)> gather =
        [](const std::string& text) { return std::vector<std::string>{text}; };
  } team;
};

struct EnsembleSummary {
  int types = 0;
  int total = 0;        ///< trials in this shard's part of the plan
  int done_before = 0;  ///< found complete: listed in the manifest, checksum verified (resume)
  int unverified = 0;   ///< files present but not verified (not listed, or changed): run again
  int ran = 0, failed = 0;
  int jobs = 1;
  double wall_s = 0.0;
  std::filesystem::path trial_dir, failure_log;
  /// Team runs, on the coordinator: the sums over every member (ran, failed, total, done_before)
  /// are in the fields above; on every member: whether any member had a failed trial.
  bool team_failed = false;
};

/// Every trial of `spec` in the global order (mass, then diameter, then trial index), each
/// type validated first (SceneError before any work starts); `extension` names the files.
std::vector<TrialSpec> plan_trials(const EnsembleSpec& spec, const std::string& extension);

/// The settings a manifest records for `spec` written with `format`.
ManifestSettings manifest_settings(const EnsembleSpec& spec, const std::string& format);

/// Simulates one trial: the intruder inserted (insert-and-wait), then sampled every
/// 1 / output.intruder_rate_hz from the insertion to the end. Throws CollapseError (also when
/// the intruder never finds room before the end).
TrialRecord run_intruder_trial(const EnsembleSpec& spec, const TrialSpec& trial);

class EnsembleRunner {
 public:
  EnsembleRunner(EnsembleSpec spec, RunnerOptions options, const StorageBackend& backend);
  /// Runs the trials of this shard that are not done yet. Prints one line of what it does
  /// and the progress to stderr. A failed trial is logged and counted; it never stops the rest.
  EnsembleSummary run();

  /// Overridable per-trial work (tests inject faults): simulate and write one trial.
  std::function<void(const TrialSpec&, TrajectoryWriter&)> execute;

 private:
  /// The manifest this run continues (or a new one); refuses other settings.
  void open_manifest();
  bool is_done(const TrialSpec& trial) const;
  void finished(const TrialSpec& trial);
  void failed(const TrialSpec& trial, const std::string& what);
  void save_manifest(bool force);

  EnsembleSpec spec_;
  RunnerOptions options_;
  const StorageBackend& backend_;
  std::mutex log_mutex_;
  std::ofstream failure_log_;
  std::vector<std::string> team_lines_;  ///< a team member's finished trials and failures
  std::mutex manifest_mutex_;
  Manifest manifest_;
  double last_save_s_ = -1e300;
};

}  // namespace vibrobed::experiment
