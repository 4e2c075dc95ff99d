#include "vibrobed/experiment/trajectory.hpp"

#include <fmt/core.h>

#include <map>
#include <mutex>
#include <stdexcept>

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

}  // namespace vibrobed::experiment
