#include "vibrobed/experiment/trajectory.hpp"

#include <fcntl.h>
#include <fmt/core.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "vibrobed/experiment/io_fault.hpp"
#include "vibrobed/experiment/sampling.hpp"

namespace vibrobed::experiment {

namespace {
struct Registry {
  std::mutex mutex;
  std::map<std::string, StorageBackend> backends;
};
Registry& registry() {
  static Registry r;
  return r;
}
}  // namespace

void register_backend(StorageBackend backend) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  const std::string name = backend.name;
  r.backends[name] = std::move(backend);
}

const StorageBackend& backend(const std::string& name) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  const auto it = r.backends.find(name);
  if (it != r.backends.end()) return it->second;
  std::string names;
  for (const auto& [n, b] : r.backends) names += (names.empty() ? "" : ", ") + n;
  throw std::invalid_argument(
      fmt::format("--format {}: not available in this build (available: {})", name,
                  names.empty() ? "none" : names));
}

const StorageBackend* backend_for_file(const std::filesystem::path& path) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (const auto& [n, b] : r.backends)
    if (path.extension() == b.extension) return &b;
  return nullptr;
}

std::vector<std::string> backend_names() {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> out;
  for (const auto& [n, b] : r.backends) out.push_back(n);
  return out;
}

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail_errno(const char* what, const fs::path& file, int err) {
  throw IoFault(fmt::format("{} '{}': {}", what, file.string(), std::strerror(err)));
}

int create_file(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail_errno("cannot create", file, errno);
  return fd;
}

std::string csv_text(const std::vector<analysis::TrajectoryFrame>& frames, double width_m,
                     double d0_m, double insertion_time_s) {
  std::ostringstream os;
  analysis::write_trajectory_csv(os, frames, width_m, d0_m, insertion_time_s);
  return os.str();
}

}  // namespace

TrajectoryCsvStream::TrajectoryCsvStream(fs::path path, double container_width_m,
                                         double granule_diameter_m, std::size_t max_pending_bytes)
    : path_(std::move(path)),
      tmp_(path_.string() + ".tmp"),
      spill_tmp_(path_.string() + ".body.tmp"),
      width_m_(container_width_m),
      d0_m_(granule_diameter_m),
      max_pending_(max_pending_bytes),
      header_nan_(csv_text({}, container_width_m, granule_diameter_m, std::nan(""))),
      one_(1) {
  fd_ = create_file(tmp_);  // a read-only or missing folder fails here, before any work
}

TrajectoryCsvStream::~TrajectoryCsvStream() {
  if (!committed_) discard();
}

void TrajectoryCsvStream::discard() noexcept {
  if (fd_ >= 0) ::close(fd_);
  if (spill_fd_ >= 0) ::close(spill_fd_);
  fd_ = spill_fd_ = -1;
  ::unlink(tmp_.c_str());
  ::unlink(spill_tmp_.c_str());
}

void TrajectoryCsvStream::append(int fd, const fs::path& file, const std::string& bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_errno("cannot write", file, errno);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  written_ += bytes.size();
}

void TrajectoryCsvStream::set_insertion_time(double insertion_time_s) {
  if (header_written_) return;
  append(fd_, tmp_, csv_text({}, width_m_, d0_m_, insertion_time_s));
  header_written_ = true;
  if (spill_fd_ >= 0) {  // the frames that did not fit in memory, in order, before the rest
    if (::close(spill_fd_) != 0) fail_errno("cannot write", spill_tmp_, errno);
    spill_fd_ = -1;
    const int in = ::open(spill_tmp_.c_str(), O_RDONLY | O_CLOEXEC);
    if (in < 0) fail_errno("cannot open", spill_tmp_, errno);
    std::string block(std::size_t{1} << 16, '\0');
    for (;;) {
      const ssize_t n = ::read(in, block.data(), block.size());
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        const int err = errno;
        ::close(in);
        fail_errno("cannot read", spill_tmp_, err);
      }
      if (n == 0) break;
      try {
        append(fd_, tmp_, block.substr(0, static_cast<std::size_t>(n)));
      } catch (...) {
        ::close(in);
        throw;
      }
    }
    ::close(in);
    ::unlink(spill_tmp_.c_str());
  }
  append(fd_, tmp_, pending_);
  std::string().swap(pending_);
}

void TrajectoryCsvStream::write(const analysis::TrajectoryFrame& frame) {
  if (committed_) throw std::logic_error("TrajectoryCsvStream::write after commit");
  one_[0] = frame;
  std::string text = csv_text(one_, width_m_, d0_m_, std::nan(""));
  if (text.compare(0, header_nan_.size(), header_nan_) != 0)
    throw std::logic_error("trajectory csv: a frame's text does not start with the header");
  text.erase(0, header_nan_.size());
  ++frames_;
  if (header_written_) {
    append(fd_, tmp_, text);
    return;
  }
  if (pending_.size() + text.size() <= max_pending_) {
    pending_ += text;
    return;
  }
  // Over the bound: what waited and this frame go to the spill file, in order.
  if (spill_fd_ < 0) spill_fd_ = create_file(spill_tmp_);
  append(spill_fd_, spill_tmp_, pending_);
  std::string().swap(pending_);
  append(spill_fd_, spill_tmp_, text);
}

void TrajectoryCsvStream::commit(double insertion_time_s) {
  if (committed_) return;
  set_insertion_time(insertion_time_s);
  if (::fsync(fd_) != 0) fail_errno("cannot flush", tmp_, errno);
  const int rc = ::close(fd_);
  fd_ = -1;
  if (rc != 0) fail_errno("cannot write", tmp_, errno);
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) fail_errno("cannot rename into", path_, errno);
  committed_ = true;
  // The rename itself is durable once the folder is flushed (best effort, as the manifest).
  fs::path dir = path_.parent_path();
  if (dir.empty()) dir = ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

RunSummary run_with_trajectory_stream(const Scene& scene, double duration_s,
                                      double snapshot_every_s, TrajectoryCsvStream& out,
                                      const std::function<void(std::size_t)>& after_frame) {
  std::size_t k = 0;
  double inserted_at_s = std::nan("");
  const RunSummary s = run_trajectory_frames(
      scene, duration_s, snapshot_every_s,
      [&](const analysis::TrajectoryFrame& f, const Engine& engine) {
        if (f.intruder) out.set_insertion_time(engine.intruder_inserted_at_s());  // the header
        out.write(f);
        if (after_frame) after_frame(k);
        ++k;
      },
      inserted_at_s);
  out.commit(inserted_at_s);
  return s;
}

}  // namespace vibrobed::experiment
