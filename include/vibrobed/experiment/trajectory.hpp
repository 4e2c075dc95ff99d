// Trajectory storage behind a small interface. A study hands a finished trial (its header and
// the intruder's samples) to a TrajectoryWriter; `vibrobed analyze` reads files back through a
// TrajectoryReader. Backends register themselves by name (the rosbag backend, in the ROS build:
// vibrobed/bag/bag_trajectory.hpp); the experiment layer itself knows no file format.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "vibrobed/analysis/csv.hpp"
#include "vibrobed/core/engine.hpp"
#include "vibrobed/core/intruder_sample.hpp"
#include "vibrobed/experiment/run_summary.hpp"

namespace vibrobed::experiment {

// The intruder's samples are the core's (core/intruder_sample.hpp).
using vibrobed::intruder_sample;
using vibrobed::IntruderSample;

/// Every intruder present at one sampling instant (bag: one ~intruders message), with the
/// floor there. floor_* are NaN when not recorded (the H5MD writer then uses the scene's
/// sinusoid).
struct IntruderFrame {
  double t_s = 0.0;
  double floor_y_m = std::numeric_limits<double>::quiet_NaN();
  double floor_vy_mps = std::numeric_limits<double>::quiet_NaN();
  std::vector<IntruderSample> intruders;  ///< by id, present ones only
};

/// What the container does from t_s on (bag: one ~vibration message): recorded at the start
/// and at every change of Engine::vibration().changes, stamped with the change's sim time.
struct VibrationRecord {
  double t_s = 0.0;
  VibrationState state;
};

/// One trial as stored: what made it and the intruders' samples in time order.
struct TrialRecord {
  std::string scene_file;               ///< the base scene's file, as given
  std::string scene_yaml;               ///< the effective scene (io::scene_to_yaml)
  std::uint64_t seed = 0;               ///< the trial's engine seed
  double inserted_at_s = 0.0;           ///< stamp of the run description (the first intruder's)
  std::vector<IntruderSample> samples;  ///< the first intruder (~intruder/state)
  /// Every intruder at every instant (~intruders); empty: one frame per sample of `samples`
  /// (trial_frames()).
  std::vector<IntruderFrame> frames;
  std::vector<VibrationRecord> vibration;  ///< ~vibration; may be empty (then not written)
};

/// trial.frames, or when empty one frame per sample (the present ones as its one intruder).
inline std::vector<IntruderFrame> trial_frames(const TrialRecord& trial) {
  if (!trial.frames.empty()) return trial.frames;
  std::vector<IntruderFrame> out;
  out.reserve(trial.samples.size());
  for (const IntruderSample& s : trial.samples) {
    IntruderFrame f;
    f.t_s = s.t_s;
    if (s.present) f.intruders.push_back(s);
    out.push_back(std::move(f));
  }
  return out;
}

/// What a reader finds in one file. A node's recording may hold several insertions (after
/// resets). `samples` holds every intruder's samples (from ~intruders when the file has it,
/// else ~intruder/state: files written before several intruders), each with its id, in time
/// order; an instant with no intruder present gives one sample with present = false.
struct TrajectoryFile {
  bool has_scene = false;
  std::string scene_yaml;  ///< the first run description's scene
  std::vector<IntruderSample> samples;
  /// The recorded ~vibration, in time order; empty in files written before it existed.
  std::vector<VibrationRecord> vibration;
};

/// Writes one trial per file, atomically: after write() returns, `path` is complete; when it
/// throws, `path` is untouched (no partial file left under that name).
class TrajectoryWriter {
 public:
  virtual ~TrajectoryWriter() = default;
  virtual void write(const std::filesystem::path& path, const TrialRecord& trial) = 0;
};

/// Reads a file written by the backend's writer (or the node). Throws std::runtime_error with
/// "<path>: ..." when the file cannot be read or holds no intruder samples.
class TrajectoryReader {
 public:
  virtual ~TrajectoryReader() = default;
  virtual TrajectoryFile read(const std::filesystem::path& path) = 0;
};

/// A storage format: its name for --format, the file extension and the factories.
/// Writers and readers are used by one thread each; a backend serialises what its library
/// needs serialised.
struct StorageBackend {
  std::string name;       ///< "bag", "h5md"
  std::string extension;  ///< with the dot: ".bag"
  std::string description;
  std::function<std::unique_ptr<TrajectoryWriter>()> make_writer;
  std::function<std::unique_ptr<TrajectoryReader>()> make_reader;
};

/// Registers (or replaces) a backend under backend.name.
void register_backend(StorageBackend backend);
/// The backend called `name`; throws std::invalid_argument naming the formats this build has.
const StorageBackend& backend(const std::string& name);
/// The backend whose extension `path` has, or nullptr.
const StorageBackend* backend_for_file(const std::filesystem::path& path);
/// Names of the registered backends, sorted ("bag, h5md").
std::vector<std::string> backend_names();

/// `vibrobed run --trajectory-csv`: the trajectory CSV (analysis::write_trajectory_csv's
/// format, byte for byte) written while the run goes, atomically. Frames go to `<path>.tmp`
/// as they come, one write(2) each, so memory does not grow with the run; commit() fsyncs and
/// renames it to `path`. Destroyed without commit() (an exception, a signal stop) it removes
/// its temporary files: no partial file is ever left under `path`.
/// The header names the insertion time, known only once the intruder is in: until then
/// (set_insertion_time() or commit()) frames wait in memory, at most `max_pending_bytes`;
/// beyond that in a second temporary file, `<path>.body.tmp`, copied in after the header.
/// Write errors (full disk, read-only or vanished folder) throw IoFault naming the file.
class TrajectoryCsvStream {
 public:
  static constexpr std::size_t kDefaultMaxPendingBytes = std::size_t{1} << 20;

  TrajectoryCsvStream(std::filesystem::path path, double container_width_m,
                      double granule_diameter_m,
                      std::size_t max_pending_bytes = kDefaultMaxPendingBytes);
  ~TrajectoryCsvStream();
  TrajectoryCsvStream(const TrajectoryCsvStream&) = delete;
  TrajectoryCsvStream& operator=(const TrajectoryCsvStream&) = delete;

  /// Writes the header (metadata insertion_time_s unless NaN) and whatever waited; once only.
  void set_insertion_time(double insertion_time_s);
  bool header_written() const { return header_written_; }
  /// Appends one frame: to the temporary file once the header is out, else to the waiting
  /// frames.
  void write(const analysis::TrajectoryFrame& frame);
  /// Writes the header if not yet (with this insertion time), fsyncs, renames to path().
  void commit(double insertion_time_s);

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temp_path() const { return tmp_; }
  std::size_t frames() const { return frames_; }
  /// Bytes of frames held in memory now (at most max_pending_bytes).
  std::size_t pending_bytes() const { return pending_.size(); }
  /// Bytes written to the temporary files so far.
  std::size_t bytes_written() const { return written_; }

 private:
  void append(int fd, const std::filesystem::path& file, const std::string& bytes);
  void discard() noexcept;

  std::filesystem::path path_, tmp_, spill_tmp_;
  double width_m_, d0_m_;
  std::size_t max_pending_;
  std::string header_nan_;  ///< the header without insertion time: stripped from each frame
  std::vector<analysis::TrajectoryFrame> one_;
  std::string pending_;
  int fd_ = -1, spill_fd_ = -1;
  bool header_written_ = false, committed_ = false;
  std::size_t frames_ = 0, written_ = 0;
};

/// Runs the scene like run_with_trajectory() (the same frames at the same instants) and hands
/// each frame to `out` as it is made, then commits `out`. `after_frame(k)` (if set) runs after
/// frame k went to `out`; an exception from it (e.g. Interrupted) ends the run with `out`
/// uncommitted. A watchdog stop still commits the frames so far (summary.completed = false).
RunSummary run_with_trajectory_stream(const Scene& scene, double duration_s,
                                      double snapshot_every_s, TrajectoryCsvStream& out,
                                      const std::function<void(std::size_t)>& after_frame = {});

}  // namespace vibrobed::experiment
