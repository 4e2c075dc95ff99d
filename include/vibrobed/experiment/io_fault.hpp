// I/O faults (a full disk, a read-only or vanished folder) as one exception type, so that the
// runner stops at the first one with one clear line instead of counting every later trial as a
// failure of its own, and the command exits with its I/O status (cli/exit_codes.hpp: 5).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace vibrobed::experiment {

class IoFault : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// fsync(2) of a written file, so a rename that follows publishes durable bytes. Throws IoFault.
void fsync_file(const std::filesystem::path& path);

}  // namespace vibrobed::experiment
