#include "vibrobed/experiment/trajectory.hpp"

#include <fmt/core.h>

#include <map>
#include <mutex>
#include <stdexcept>

namespace vibrobed::experiment {

IntruderSample intruder_sample(const Engine& engine, std::uint32_t trial) {
  IntruderSample s;
  s.t_s = engine.time();
  s.trial = trial;
  s.inserted_at_s = engine.intruder_inserted_at_s();
  const auto index = engine.intruder_index();
  if (!index) {
    s.inserted_at_s = 0.0;
    s.present = false;
    return s;
  }
  const Scene& scene = engine.scene();
  const DiskState d = engine.disk(*index);
  s.present = true;
  s.x_m = d.position_m.x();
  s.x_unwrapped_m = d.position_m.x() +
                    (scene.periodic_x ? static_cast<double>(d.image_x) * engine.width_m() : 0.0);
  s.y_m = d.position_m.y();
  s.vx_mps = d.velocity_mps.x();
  s.vy_mps = d.velocity_mps.y();
  s.theta_rad = d.theta_rad;
  s.omega_radps = d.omega_radps;
  s.diameter_ratio =
      scene.granule_diameter_m > 0.0 ? 2.0 * d.radius_m / scene.granule_diameter_m : 0.0;
  s.mass_ratio = scene.granule_mass_kg > 0.0 ? d.mass_kg / scene.granule_mass_kg : 0.0;
  s.bottom_height_m = d.position_m.y() - d.radius_m;
  return s;
}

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
