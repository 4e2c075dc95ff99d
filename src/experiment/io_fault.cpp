#include "vibrobed/experiment/io_fault.hpp"

#include <fcntl.h>
#include <fmt/core.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace vibrobed::experiment {

void fsync_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw IoFault(fmt::format("cannot open '{}': {}", path.string(), std::strerror(errno)));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0)
    throw IoFault(fmt::format("cannot fsync '{}': {}", path.string(), std::strerror(err)));
}

}  // namespace vibrobed::experiment
