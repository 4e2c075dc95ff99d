// Scene files: the one YAML schema shared by the node and the command line.
//
// A scene file is a map of sections; every key is optional and defaults to Scene{}
// (config/main_experiment.yaml lists and documents all of them):
//
//   name: main_experiment
//   container: {width_d0: 30, periodic_x: true, ceiling_d0: 200}
//   vibration: {frequency_hz: 10, gamma: 3.6, gravity_mps2: 9.8}
//   granule: {count: 180, diameter_m: 1.5e-3, mass_kg: 1e-5, inertia_factor: 0.5}
//   initial: {lattice_spacing_d0: 2, speed_mps: 0.1, seed: 1}
//   contact:
//     granule_granule: {mu: 0.2, beta0: 0, e0: 0.4}
//     granule_wall: {mu: 0.2, beta0: 0, e0: 0.2}
//     intruder_granule: {...}   # optional; present => Scene::intruder_contacts_set
//     intruder_wall: {...}      # optional; missing keys copy the granule values
//     v0_mps: 1
//     restitution: velocity_dependent   # or constant
//   collapse: {model: tc, v_crit_mps: 1e-6, tc_s: 3e-6, v_rebound_mps: 1e-2}   # vcrit | tc
//   intruders:                # a list; ids 0, 1, ... in this order
//     - {insert_time_s: 0.6, diameter_ratio: 15, mass_ratio: 1, height_d0: 40, x_d0: 15,
//        replaces: highest, contact: {granule: {mu: 0.2}, wall: {...}}}
//   intruder: {enabled: true, ...}   # the one-entry shorthand (enabled defaults to true)
//   vibration: {..., horizontal_amplitude_m: 0, horizontal_frequency_hz: 0,
//               horizontal_phase_rad: 0,
//               protocol: [{at_s: 1, frequency_hz: 20, gamma: 3, ramp_s: 2}, ...]}
//   run: {duration_s: 2}
//   numerics: {floor_tolerance_m: 1e-14, max_events_per_disk_per_ms: 20000}
//   output: {intruder_rate_hz: 100, bed_state_rate_hz: 30}
//
// Errors are SceneError with a one-line message "ORIGIN:LINE: KEY: problem (allowed: ...)"
// (":LINE" when the line is known); range errors from validate() keep its wording,
// "ORIGIN:LINE: vibration.gamma = -1: must be a finite number >= 0".
#pragma once

#include <string>
#include <vector>

#include "vibrobed/core/scene.hpp"

namespace vibrobed {

/// Reads and validates a scene file. Throws SceneError (also for an unreadable file).
Scene load_scene_file(const std::string& path);

/// Parses and validates a scene from YAML text; `origin` names it in error messages.
/// Starts from Scene{} and overrides the keys present. Throws SceneError, nothing else.
Scene load_scene_string(const std::string& yaml, const std::string& origin = "<string>");

/// All keys of the scene as YAML, with units in comments. Loading the result gives back
/// the same scene field by field (doubles are written in their shortest exact form). The
/// contact.intruder_* maps are written only when scene.intruder_contacts_set.
std::string scene_to_yaml(const Scene& scene);

/// Sets one key from text, as on the command line (`--set vibration.gamma=4`):
/// apply_override(scene, "vibration.gamma", "4"). Checks the key and the value's type
/// (and that numbers are finite), NOT the ranges and cross-key rules: call validate() after
/// the last override. Throws SceneError for an unknown key or a value of the wrong type.
/// `intruder.KEY` sets the first intruder's KEY (`intruder.enabled=true|false` adds or removes
/// it); `intruders.K.KEY` sets entry K (K = the count appends one). The protocol is a list:
/// not settable here.
/// Setting a contact.intruder_* key sets intruder_contacts_set (the other intruder map
/// starts from the granule values); while it is unset, contact.granule_* overrides are
/// mirrored into the intruder maps, as the loader does.
void apply_override(Scene& scene, const std::string& dotted_key, const std::string& value);

/// Applies "key=value" assignments in order (split at the first '='), then validate().
/// Throws SceneError naming the assignment.
void apply_overrides(Scene& scene, const std::vector<std::string>& assignments);

/// The dotted keys of the schema, in file order (for help texts and completion); the lists'
/// entries have their own keys (intruder_keys(), protocol_keys()).
std::vector<std::string> scene_keys();
/// Keys of one `intruders:` entry (also `--set intruder.KEY` and `--set intruders.K.KEY`).
std::vector<std::string> intruder_keys();
/// Keys of one `vibration.protocol:` step.
std::vector<std::string> protocol_keys();

}  // namespace vibrobed
