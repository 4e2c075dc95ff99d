// The H5MD trajectory backend (H5MD 1.1 on Debian's libhdf5): one trial per .h5 file.
//
// Layout (every time series with step, time and value; value's first axis is the frame):
//   /h5md                         version = [1, 1]; author/name; creator/{name, version}
//   /particles/intruders/box      dimension = 2, boundary = ["periodic"|"none", "none"],
//                                 edges = [W, ceiling] [m]
//   /particles/intruders/{position, velocity}      value [frames, 1, 2]   [m], [m/s]
//   /particles/intruders/{angle, angular_velocity, x_unwrapped, bottom_height, present}
//                                                  value [frames, 1]      [rad], [rad/s], [m]
//   /particles/intruders/{id, diameter_ratio, mass_ratio}                 value [1]
//   /observables/floor/{position, velocity}        value [frames]         [m], [m/s]
//   /parameters/vibrobed          scene_file, scene_yaml, seed, trial, inserted_at_s
// Datasets are chunked and extensible along the frame axis; frames are appended in blocks as
// they come. The file is written under a temporary name and renamed when complete (atomic,
// like the bag backend). Object time stamps are off, so equal trials give equal bytes.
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
  void append(const IntruderSample& sample);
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
