// The experiment folder as a unit: manifest.yaml records what made its trials (the effective
// scene, the command line, the seed derivation, the package version, the format) and, for each
// finished trial, its file and SHA-256. A lock (flock(2) on .lock) keeps a second run out while
// one works on the folder.
//
// Resume rule: a trial counts as done only when the manifest lists it with settings equal to
// this run's and its file's SHA-256 matches; any other file is run again (atomically replaced).
// A folder whose manifest has other settings is refused with one line naming the differences,
// unless the run asks to start over (its old trials are then moved aside, never deleted).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vibrobed::experiment {

/// The SHA-256 of a file's bytes, lower-case hex (OpenSSL's libcrypto). Throws
/// std::runtime_error when the file cannot be read.
std::string sha256_file(const std::filesystem::path& path);

/// What must be equal for trials to belong to one ensemble.
struct ManifestSettings {
  std::string scene_yaml;   ///< the effective base scene (after --set), intruder type aside
  double duration_s = 0.0;  ///< simulated seconds per trial
  std::uint64_t master_seed = 0;
  std::string seed_derivation;  ///< name and version of the derivation (seed.hpp)
  std::string format;           ///< storage backend name
  std::string trial_folder;     ///< "bags"

  /// Empty when equal; else "duration_s 1 -> 2, scene: vibration.gamma 3.6 -> 4, ...".
  std::string differences(const ManifestSettings& other) const;
};

struct ManifestTrial {
  std::string sha256;
  std::uint64_t seed = 0;
  std::uintmax_t bytes = 0;
};

class Manifest {
 public:
  static constexpr const char* kFileName = "manifest.yaml";
  static constexpr const char* kFormat = "vibrobed experiment manifest v1";

  ManifestSettings settings;
  std::string package_version;
  std::string command_line;
  std::map<std::string, ManifestTrial> trials;  ///< by file, relative to the folder

  /// The folder's manifest, or nullopt when there is none. Throws std::runtime_error naming the
  /// file when it exists but cannot be parsed.
  static std::optional<Manifest> load(const std::filesystem::path& folder);
  /// Writes folder/manifest.yaml atomically: a temporary file, fsync, rename, fsync of the folder.
  void save(const std::filesystem::path& folder) const;
  /// Whether `file` (relative) is listed and its bytes still have the recorded checksum.
  bool verified(const std::filesystem::path& folder, const std::string& file) const;
};

/// An exclusive flock(2) on folder/.lock, released when destroyed (and by the kernel when the
/// process dies, so a crashed run never leaves the folder locked).
class FolderLock {
 public:
  /// wait = false: throws std::runtime_error at once when another process holds the lock;
  /// wait = true: prints one line to stderr and blocks until it is free.
  FolderLock(const std::filesystem::path& folder, bool wait);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace vibrobed::experiment
