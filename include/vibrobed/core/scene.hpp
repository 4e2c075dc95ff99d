// The scene: every physical and numerical parameter of a run. One schema, shared by the
// YAML loader (io/scene_loader.hpp), the node and the command line. Defaults are the paper's
// main experiment (Gamma = 3.6, f = 10 Hz, N = 180, d0 = 1.5 mm, W = 30 d0, periodic x) and
// Table I. Every key is documented with its unit and default in config/main_experiment.yaml.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vibrobed {

/// Thrown for an invalid scene: the message names the key and what is allowed.
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  /// An error about one key; `key` is its dotted YAML name ("vibration.gamma").
  SceneError(std::string key, const std::string& message)
      : std::runtime_error(message), key_(std::move(key)) {}
  /// The dotted YAML key the error is about; empty when it is about no single key (syntax).
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

/// Collision parameters of one kind of contact (paper Table I).
struct ContactParams {
  double mu = 0.2;     ///< Coulomb friction coefficient [-], >= 0
  double beta0 = 0.0;  ///< maximum tangential restitution [-], in [-1, 1]
  double e0 = 0.4;     ///< restitution slope of Eq. 5 [-], e(v) = 1 - e0 (v/v0)^0.2, >= 0
};

/// How the normal restitution depends on the impact speed.
enum class RestitutionModel {
  VelocityDependent,  ///< Eq. 5: e(v) = 1 - e0 (v/v0)^0.2, clamped to [0, 1]
  Constant            ///< e = 1 - e0 for every impact (Eq. 5 at v = v0)
};

/// Remedy against inelastic collapse.
enum class CollapseModel {
  VCrit,  ///< the paper's rule only: e = 1 when the normal impact speed is below v_crit
  TC      ///< v_crit rule plus Luding-McNamara TC model: e = 1 when either disk collided
          ///< less than tc_s ago
};

/// Which granule an intruder replaces when it is inserted.
enum class ReplaceRule {
  Highest,  ///< the highest granule then (in flight: the bed is least disturbed); the default
  Nearest,  ///< the granule nearest to the insertion spot
  Random    ///< a granule drawn with a generator seeded by initial.seed and the intruder's id
};

/// One intruder: a disk of diameter_ratio d0 and mass_ratio m0 that replaces one granule at
/// insert_time_s, created at rest at (x_d0, height_d0) d0. YAML: one entry of `intruders:`,
/// or the one-entry shorthand `intruder:`.
struct IntruderSpec {
  double insert_time_s = 0.6;  ///< t0: when one granule is replaced by the intruder [s]
  double diameter_ratio = 15;  ///< d_I / d0 [-]
  double mass_ratio = 1;       ///< m_I / m0 [-]
  double height_d0 = 40;       ///< centre height above the mean floor, in d0 [-]
  std::optional<double> x_d0;  ///< centre x, in d0 [-]; unset: W/2
  ReplaceRule replaces = ReplaceRule::Highest;
  /// q in its moment of inertia I = q m a^2 [-]; unset: granule.inertia_factor (a sensitivity
  /// knob: the paper does not give the intruder's inertia).
  std::optional<double> inertia_factor;
  /// Its own contact parameters; unset: the scene's contact.intruder_granule / intruder_wall.
  std::optional<ContactParams> granule_contact, wall_contact;
};

/// One step of a vibration protocol (YAML: an entry of `vibration.protocol`). Unset values
/// keep what the floor does when the step starts. A step with ramp_s > 0 changes f (linear
/// chirp, continuous phase) and the amplitude (smoothstep, so the floor's velocity never
/// jumps) over ramp_s; a step without a ramp applies at the next instant the moving part is
/// at its mean position, as live changes do (docs/engine.md "Vibration protocols").
struct ProtocolStep {
  double at_s = 0.0;                              ///< start, from the protocol's start [s]
  std::optional<double> frequency_hz;             ///< target f [Hz]
  std::optional<double> gamma;                    ///< target Gamma [-] (or amplitude_m, not both)
  std::optional<double> amplitude_m;              ///< target A [m]
  double ramp_s = 0.0;                            ///< ramp length [s]; 0: a step
  std::optional<double> horizontal_amplitude_m;   ///< target A_x [m]
  std::optional<double> horizontal_frequency_hz;  ///< target f_x [Hz]
};

struct Scene {
  std::string name = "main_experiment";

  // Container
  double width_d0 = 30;     ///< W / d0 [-]
  bool periodic_x = true;   ///< true: periodic in x; false: fixed side walls
  double ceiling_d0 = 200;  ///< ceiling height above the mean floor, in d0 [-]

  // Vibration, Eq. 6: y_f(t) = -Gamma g (2 pi f)^-2 cos(2 pi f t)
  double frequency_hz = 10.0;  ///< f [Hz], in limits::kFrequencyHz
  double gamma = 3.6;          ///< Gamma [-], in limits::kGamma
  double gravity_mps2 = 9.8;   ///< g [m/s^2], in limits::kGravityMps2
  // Horizontal shaking of the container: x_c(t) = A_x sin(2 pi f_x t + phi_x). With side
  // walls they move with it; the floor's x velocity enters the friction law at floor contacts.
  double horizontal_amplitude_m = 0.0;   ///< A_x [m], in limits::kHorizontalAmplitudeM; 0: off
  double horizontal_frequency_hz = 0.0;  ///< f_x [Hz], in limits::kFrequencyHz when A_x > 0
  double horizontal_phase_rad = 0.0;     ///< phi_x [rad]
  /// Scripted vibration, run from t = 0 (steps in order of at_s).
  std::vector<ProtocolStep> protocol;

  // Granules
  int num_granules = 180;              ///< N
  double granule_diameter_m = 1.5e-3;  ///< d0 [m]
  double granule_mass_kg = 1.0e-5;     ///< m0 [kg]; only mass ratios matter for the dynamics
  double inertia_factor = 0.5;         ///< q in I = q m a^2 (0.5: uniform disk)

  // Initial state: square lattice, spacing lattice_spacing_d0 * d0, velocity components
  // uniform in [-initial_speed_mps, initial_speed_mps], no spin.
  double lattice_spacing_d0 = 2.0;
  double initial_speed_mps = 0.1;
  std::uint64_t seed = 1;

  // Collisions (Table I)
  ContactParams granule_granule{0.2, 0.0, 0.4};
  ContactParams granule_wall{0.2, 0.0, 0.2};  ///< granule with floor, ceiling, side walls
  /// The intruders' defaults (an intruder may have its own, IntruderSpec::granule_contact).
  /// false: intruders use the granule values. Intruder-intruder contacts use the mean of the
  /// two intruders' intruder-granule parameters.
  bool intruder_contacts_set = false;
  ContactParams intruder_granule{0.2, 0.0, 0.4};
  ContactParams intruder_wall{0.2, 0.0, 0.2};
  double v0_mps = 1.0;  ///< v0 of Eq. 5 [m/s]
  RestitutionModel restitution = RestitutionModel::VelocityDependent;

  // Inelastic-collapse avoidance. The defaults are the `accurate` preset (docs/tradeoff.md):
  // TC at t_c = 3e-6 s, where the observables are the paper's rule's, plus the minimum
  // rebound, which carries every scene the validator accepts (docs/engine.md).
  CollapseModel collapse = CollapseModel::TC;
  double v_crit_mps = 1e-6;  ///< e = 1 below this normal impact speed [m/s], >= 0
  double tc_s = 3e-6;        ///< TC model contact duration [s], > 0 with CollapseModel::TC
  /// Smooth TC collisions in a burst: while a disk of the collision is in a burst (more than
  /// 1000 events within its 1 ms watchdog window), a collision within tc_s of its previous one
  /// also takes no tangential impulse (beta = -1), so it dissipates nothing at all. Off:
  /// friction still acts there, and a disk wedged in a floor-wall corner can trade spin and
  /// motion between the two contacts at 1e9 collisions per second (docs/engine.md, "Frictional
  /// corners"). A bed without bursts is bit-identical either way.
  bool tc_smooth = true;
  /// Minimum normal rebound speed [m/s], in limits::kVReboundMps (0: off): a collision whose
  /// rebound would be slower separates at this speed (e_eff = max(e, v_rebound / v)). Bounds
  /// the collision rate of a bed pressed into a crystal on the floor or resting on it.
  double v_rebound_mps = 1e-2;
  /// Jammed contacts: a collision that takes a collapse rule (TC or the minimum rebound)
  /// while a disk touches something on the side it would rebound towards is resolved as one
  /// plastic, frictionless cluster of the touching disks it reaches (engine_jam.cpp). Off:
  /// such a solid can stop the run (a ring of disks that fills a periodic box).
  bool jam_clusters = true;
  /// Rest state [m/s], in limits::kRestSpeedMps (0: off). While the floor's acceleration
  /// stays at or below g (Gamma <= 1, no horizontal shaking), a bed whose every disk moves slower
  /// than this relative to the floor (spin: omega a) at 5 checks 10 ms apart is frozen onto
  /// the floor, and woken by the next vibration change, insertion or removal. The minimum
  /// rebound's buzz stays below 1.8e-2 m/s (docs/engine.md, "The rest state").
  double rest_speed_mps = 3e-2;

  // Intruders, inserted at their insert_time_s; ids 0, 1, ... in list order.
  std::vector<IntruderSpec> intruders;

  // Run
  double duration_s = 2.0;  ///< default run length [s]

  // Numerics
  double floor_tolerance_m = 1e-14;  ///< floor contact declared when the gap is below this [m]
  /// Watchdog: a run stops with a CollapseError when one disk takes part in more than this
  /// many events within one millisecond of simulated time (a Zeno cascade), instead of
  /// hanging; in limits::kWatchdogEventsPerMs. Largest legitimate peak measured: 8223 (main scene,
  /// seed 828 of 1-1000, first landing).
  double max_events_per_disk_per_ms = 20000;

  // Output rates used by the node and the batch commands (simulated time)
  double intruder_rate_hz = 100.0;  ///< ~intruder/state sampling [Hz of sim time]
  double bed_state_rate_hz = 30.0;  ///< ~bed_state sampling [Hz of sim time]

  // Derived quantities
  double amplitude_m() const;  ///< A = Gamma g / (2 pi f)^2
  double width_m() const { return width_d0 * granule_diameter_m; }
  double ceiling_m() const { return ceiling_d0 * granule_diameter_m; }
};

/// Checks every key against its allowed range; throws SceneError naming the first bad key,
/// its value and what is allowed ("granule.diameter_m = -1: must be a finite number > 0").
/// Errors that involve several keys name all of them in the message; SceneError::key() is
/// the one reported first.
void validate(const Scene& scene);

/// Checks that `intruder` (ratios, start position, contacts) fits the scene's box: d_I < W
/// (periodic x: d_I <= W - d0), its bottom above the floor's highest position A, its top
/// below the ceiling, between the side walls. validate() calls it for every scene.intruders
/// entry (key prefix "intruders.K"); the engine calls it for every request (the node's
/// ~insert_intruder). Throws SceneError naming the key under `prefix`.
void validate_intruder(const Scene& scene, const IntruderSpec& intruder,
                       const std::string& prefix = "intruder");

/// The single-key ranges of validate_intruder (no fit rules): for a disabled `intruder:`.
void validate_intruder_keys(const IntruderSpec& intruder, const std::string& prefix);

/// Checks one protocol step against the scene (ranges of the targets, ramp length); throws
/// SceneError naming the key under `prefix` ("vibration.protocol.2").
void validate_protocol_step(const Scene& scene, const ProtocolStep& step,
                            const std::string& prefix);

}  // namespace vibrobed
