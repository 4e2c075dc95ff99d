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
      // The paper's v_crit with TC at t_c = 3e-6 s, where the bed's temperature agrees with
      // the paper's rule alone (t_c = 1e-5 s makes it 4 % hotter), plus the minimum rebound
      // speed 1e-2 m/s: without it 1 in about 30 runs falls into a Zeno cascade at the first
      // landing even with a 10x watchdog; with it 56/56 seeds ran and no observable moved
      // beyond its statistical error (docs/tradeoff.md).
      // The watchdog counts events per disk (20000 per ms; legitimate peaks <= 3840, at Gamma = 1).
      {"accurate", {CollapseModel::TC, 1e-6, 3e-6, 1e-14, 1e-2, 20000}},
      // Scene{} defaults: since issue 9 the same values as `accurate`.
      {"default", {CollapseModel::TC, 1e-6, 3e-6, 1e-14, 1e-2, 20000}},
      // t_c = 1e-5 s with the minimum rebound: cheaper, the bed about 4 % hotter.
      {"fast", {CollapseModel::TC, 1e-6, 1e-5, 1e-12, 1e-2, 20000}},
      // t_c = 3e-5 s with the minimum rebound: cheapest before the temperature error passes
      // about 10 %; bounded event rate when f and Gamma change live (the node).
      {"realtime", {CollapseModel::TC, 1e-6, 3e-5, 1e-12, 1e-2, 20000}},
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

PresetValues accuracy_knobs(const Scene& s) {
  PresetValues v;
  v.collapse = s.collapse;
  v.v_crit_mps = s.v_crit_mps;
  v.tc_s = s.tc_s;
  v.floor_tolerance_m = s.floor_tolerance_m;
  v.v_rebound_mps = s.v_rebound_mps;
  v.max_events_per_disk_per_ms = s.max_events_per_disk_per_ms;
  return v;
}

void apply_accuracy_knobs(Scene& scene, const PresetValues& v) {
  scene.collapse = v.collapse;
  scene.v_crit_mps = v.v_crit_mps;
  scene.tc_s = v.tc_s;
  scene.floor_tolerance_m = v.floor_tolerance_m;
  scene.v_rebound_mps = v.v_rebound_mps;
  scene.max_events_per_disk_per_ms = v.max_events_per_disk_per_ms;
}

void apply_preset(Scene& scene, const std::string& name) {
  apply_accuracy_knobs(scene, preset_values(name));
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
