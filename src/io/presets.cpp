// Accuracy presets. The values are measured choices: see docs/tradeoff.md for the study
// (`vibrobed tradeoff`) they come from, and for each preset's cost and error.
#include "vibrobed/io/presets.hpp"

#include <fmt/format.h>

#include <array>

namespace vibrobed {
namespace {

struct Preset {
  const char* name;
  PresetValues values;
};

// Keep in sync with docs/tradeoff.md ("Presets").
const std::array<Preset, 4>& presets() {
  static const std::array<Preset, 4> table = {{
      // The paper's v_crit with TC at the smallest t_c that ran every seed measured (1e-6 s:
      // 40/40 main and 10/10 wavelength seeds with the watchdog at 20000, 39/40 at 2000).
      {"accurate", {CollapseModel::TC, 1e-6, 1e-6, 1e-14, 0.0, 20000}},
      // Scene{} defaults.
      {"default", {CollapseModel::TC, 1e-6, 1e-5, 1e-12, 0.0, 2000}},
      {"fast", {CollapseModel::TC, 1e-6, 1e-5, 1e-12, 0.0, 2000}},
      {"realtime", {CollapseModel::TC, 1e-6, 1e-5, 1e-12, 0.0, 2000}},
  }};
  return table;
}

std::string names_text() {
  std::string out;
  for (const Preset& p : presets()) out += std::string(out.empty() ? "" : ", ") + p.name;
  return out;
}

}  // namespace

std::vector<std::string> preset_names() {
  std::vector<std::string> out;
  for (const Preset& p : presets()) out.emplace_back(p.name);
  return out;
}

PresetValues preset_values(const std::string& name) {
  for (const Preset& p : presets())
    if (name == p.name) return p.values;
  throw SceneError("preset",
                   fmt::format("preset \"{}\": unknown preset (allowed: {})",
                               name.size() > 64 ? name.substr(0, 64) + "..." : name, names_text()));
}

void apply_preset(Scene& scene, const std::string& name) {
  const PresetValues v = preset_values(name);
  scene.collapse = v.collapse;
  scene.v_crit_mps = v.v_crit_mps;
  scene.tc_s = v.tc_s;
  scene.floor_tolerance_m = v.floor_tolerance_m;
  scene.v_rebound_mps = v.v_rebound_mps;
  scene.max_events_per_disk_per_ms = v.max_events_per_disk_per_ms;
}

std::string describe_preset(const std::string& name) {
  const PresetValues v = preset_values(name);
  return fmt::format(
      "collapse.model={} collapse.v_crit_mps={} collapse.tc_s={} collapse.v_rebound_mps={} "
      "numerics.floor_tolerance_m={} numerics.max_events_per_disk_per_ms={}",
      v.collapse == CollapseModel::TC ? "tc" : "vcrit", v.v_crit_mps, v.tc_s, v.v_rebound_mps,
      v.floor_tolerance_m, v.max_events_per_disk_per_ms);
}

}  // namespace vibrobed
