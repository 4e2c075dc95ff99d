// The H5MD trajectory backend (H5MD 1.1 on Debian's libhdf5): one trial per .h5 file.
//
// Layout (every time series with step, time and value; value's first axis is the frame; K is
// the number of intruders in the trial's scene, columns in the order of their ids 0 .. K-1):
//   /h5md                         version = [1, 1]; author/name; creator/{name, version}
//   /particles/intruders/box      dimension = 2, boundary = ["periodic"|"none", "none"],
//                                 edges = [W, ceiling] [m]
//   /particles/intruders/{position, velocity}      value [frames, K, 2]   [m], [m/s]
//   /particles/intruders/{angle, angular_velocity, x_unwrapped, bottom_height, present}
//                                                  value [frames, K]      [rad], [rad/s], [m]
//   /particles/intruders/{id, diameter_ratio, mass_ratio, inserted_at_s}  value [K]
//   /observables/floor/{position, velocity}        value [frames]         [m], [m/s]
//   /observables/vibration/{frequency, gamma, amplitude, horizontal_amplitude,
//       horizontal_frequency, ramping, protocol_step, protocol_steps, protocol_done}
//                                                  value [changes]; step = the change count,
//                                                  time = when it applied (absent: none recorded)
//   /parameters/vibrobed          scene_file, scene_yaml, seed, trial, inserted_at_s (the first
//                                 intruder's), intruder_rate_hz
// Files of one intruder written before several intruders existed (K = 1, no inserted_at_s
// dataset, no vibration) read as before. Datasets are chunked and extensible along the frame
// axis; frames are appended in blocks as they come. The file is written under a temporary name
// and renamed when complete (atomic, like the bag backend). Object time stamps are off, so
// equal trials give equal bytes.
#pragma once

#include <filesystem>
#include <memory>

#include "vibrobed/experiment/trajectory.hpp"

namespace vibrobed::experiment {

/// Appends one trial's frames to an H5MD file as they come; commit() renames it into place.
/// A writer destroyed before commit() removes its temporary file (nothing under `path`).
class H5mdTrialWriter {
 public:
  H5mdTrialWriter(const std::filesystem::path& path, const TrialRecord& header);
  ~H5mdTrialWriter();
  H5mdTrialWriter(const H5mdTrialWriter&) = delete;
  H5mdTrialWriter& operator=(const H5mdTrialWriter&) = delete;
  /// One frame with one intruder (present or not): the trial's single or first intruder.
  void append(const IntruderSample& sample);
  /// One frame with every intruder present (by id; an id outside the scene's list throws).
  void append(const IntruderFrame& frame);
  /// One vibration change (written at commit under /observables/vibration).
  void append(const VibrationRecord& change);
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The backend: name "h5md", extension ".h5".
StorageBackend h5md_backend();
/// Registers h5md_backend() (the command line does so at start).
void register_h5md_backend();

}  // namespace vibrobed::experiment
