// Accuracy presets: named sets of the engine's accuracy knobs, chosen from the measurements
// of `vibrobed tradeoff` (docs/tradeoff.md gives each preset's measured cost and error).
//
// A preset sets ONLY accuracy knobs -- collapse.model, collapse.v_crit_mps, collapse.tc_s,
// collapse.v_rebound_mps, numerics.floor_tolerance_m and numerics.max_events_per_disk_per_ms
// (the watchdog) -- and never the physics of the scene (contacts, restitution model,
// container, vibration, granules, intruder) nor the output rates.
//
//   accurate  the paper's settings as far as they run: v_crit = 1e-6 m/s (paper) with the TC
//             model at t_c = 3e-6 s, where the bed's temperature agrees with the paper's rule
//             alone; the minimum rebound speed 1e-2 m/s, which stops the rare Zeno cascades
//             of the first landing without moving any observable beyond its error; the
//             tightest floor tolerance of the study (1e-14 m)
//   default   the engine defaults (Scene{}): what a scene file without these keys gets;
//             the same values as `accurate` (issue 9: the default carries every scene)
//   fast      the default's t_c with the minimum rebound: never cascades at the vibrations
//             tried, a little cheaper, the default's errors
//   realtime  t_c = 3e-5 s with the minimum rebound: the cheapest setting before the
//             temperature error passes about 10 %, for the node (f and Gamma change live)
//
// Use: load the scene, apply_preset(), then the --set / ~param overrides, then validate().
#pragma once

#include <string>
#include <vector>

#include "vibrobed/core/scene.hpp"

namespace vibrobed {

/// The accuracy knobs a preset sets.
struct PresetValues {
  CollapseModel collapse = CollapseModel::TC;
  double v_crit_mps = 1e-6;
  double tc_s = 3e-6;
  double floor_tolerance_m = 1e-14;
  double v_rebound_mps = 1e-2;  ///< minimum rebound speed (0: off)
  /// The collapse watchdog (events of one disk per ms): it decides whether a burst of events
  /// ends the run or is let through (it never changes a trajectory that completes).
  double max_events_per_disk_per_ms = 20000;
};

/// The accuracy knobs of a scene, and setting them on one (the only places that list them).
PresetValues accuracy_knobs(const Scene& scene);
void apply_accuracy_knobs(Scene& scene, const PresetValues& knobs);

/// The preset names, in order of decreasing accuracy: accurate, default, fast, realtime.
std::vector<std::string> preset_names();

/// The knob values of a preset. Throws SceneError (key "preset") naming the allowed names.
PresetValues preset_values(const std::string& name);

/// Sets the accuracy knobs of `scene` to the preset's values (nothing else changes). Throws
/// SceneError (key "preset") listing the allowed names for an unknown name. The result is
/// valid whenever the scene was.
void apply_preset(Scene& scene, const std::string& name);

/// One line describing the preset's values, e.g. "collapse.model=tc collapse.v_crit_mps=1e-06
/// collapse.tc_s=1e-05 numerics.floor_tolerance_m=1e-12".
std::string describe_preset(const std::string& name);

}  // namespace vibrobed
