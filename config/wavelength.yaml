# vibrobed scene: the paper's wavelength tests ("Intruder Dynamics on Vibrofluidized Granular
# Surfaces", Simulation details): an aperiodic container (fixed side walls) with
# d0 = 1.5 mm, W = 100 d0, N = 600, Gamma = 3.6 and f = 10 Hz, no intruder. The horizontal
# granule distribution h(x) is integrated over 10 s and the pattern wavelength lambda is the
# first nonzero peak of its autocorrelation (Eq. 7). Vary vibration.frequency_hz,
# vibration.gamma or granule.count with --set to measure lambda(f), lambda(Gamma), lambda(N).
#
# Differences from the defaults (config/main_experiment.yaml, vibrobed::Scene{}):
# name, container.width_d0 = 100, container.periodic_x = false, granule.count = 600,
# run.duration_s = 10. Every other key has its default value.
#
# Every key is listed and documented with its unit, its default (the value of
# vibrobed::Scene{} in include/vibrobed/core/scene.hpp) and its allowed range, as in
# config/main_experiment.yaml. All keys are optional.
# Unknown keys, values of the wrong type, NaN/inf and values out of range are errors that
# name the key. Any key can be overridden on the command line: --set vibration.gamma=4.
#
# Lengths in "_d0" keys are in units of the granule diameter d0 (granule.diameter_m);
# everything else is SI, with the unit in the key name (_m, _s, _hz, _mps, _kg).
#
# Deviations from the paper:
#  - collapse.model: tc is our default remedy against inelastic collapse; the paper used the
#    v_crit rule only (collapse.model: vcrit), which fell into Zeno cascades at the first
#    landing of the lattice for 9 of 12 seeds in the measurements behind the design notes.
#  - granule.mass_kg is not given in the paper; only mass ratios matter for the dynamics.
#  - container.ceiling_d0: the paper says "a high ceiling" without a height; we use 200 d0.

# Scene name, used in logs, run info and output file names. Default: main_experiment.
# Allowed: a non-empty UTF-8 string of at most 256 bytes without control characters.
name: wavelength

container:
  # W / d0: inner width of the box in granule diameters [-]. Default: 30 (the paper's main
  # experiment); the wavelength tests: 100. Allowed: [3, 100000].
  width_d0: 100
  # true: periodic in x (the paper's main experiment); false: fixed side walls ("aperiodic",
  # the paper's wavelength tests). Default: true; here: false. Allowed: true, false.
  periodic_x: false
  # Height of the fixed ceiling above the mean floor position, in d0 [-]. Default: 200
  # (not in the paper, see above). Allowed: (0, 100000], and high enough for the initial
  # lattice: its top row must stay below the ceiling (see granule.count).
  ceiling_d0: 200

vibration:
  # Floor motion, Eq. 6: y_f(t) = -Gamma g (2 pi f)^-2 cos(2 pi f t); amplitude
  # A = Gamma g / (2 pi f)^2 (about 8.9 mm = 5.96 d0 here).
  # f: vibration frequency [Hz]. Default: 10 (paper). Allowed: [1, 500]
  # (the carried range, include/vibrobed/core/limits.hpp; also for live changes).
  frequency_hz: 10
  # Gamma: dimensionless peak floor acceleration, A (2 pi f)^2 / g [-]. Default: 3.6 (paper).
  # Allowed: [0, 20] (0: the floor does not move).
  gamma: 3.6
  # g: gravitational acceleration, along -y [m/s^2]. Default: 9.8 (paper). Allowed: [0, 100]
  # (0: no gravity, the floor then stands still whatever gamma; used by the hard-disk gas test).
  gravity_mps2: 9.8
  # Horizontal shaking of the container: x_c(t) = A_x sin(2 pi f_x t + phi_x) (not in the
  # paper; its closing idea). The floor's x velocity enters the friction law at floor
  # contacts; side walls (periodic_x: false) move with the container, with exact wall events.
  # A disk resting on the floor feels the floor's motion only through its impacts (the
  # minimum rebound keeps it hopping): on average at most mu m g, Coulomb's bound
  # (docs/engine.md "Horizontal shaking").
  # A_x [m]. Default: 0 (off). Allowed: [0, 1], with A_x (2 pi f_x)^2 <= 20 g.
  horizontal_amplitude_m: 0
  # f_x [Hz]. Default: 0. Allowed: [1, 500] when horizontal_amplitude_m > 0, else >= 0.
  horizontal_frequency_hz: 0
  # phi_x [rad]. Default: 0. Allowed: any finite number.
  horizontal_phase_rad: 0
  # Scripted vibration: a list of steps, run from t = 0, each
  #   {at_s, frequency_hz, gamma or amplitude_m, ramp_s, horizontal_amplitude_m,
  #    horizontal_frequency_hz}
  # at_s [s] from t = 0, in [0, 1e9], >= the previous step's at_s + ramp_s. The targets are
  # optional: one left out keeps its value (only frequency_hz given: Gamma is kept). ramp_s
  # [s], default 0, in [0, 1e6]: 0 is a step, applied at the next instant the floor (or the
  # container) passes its mean position; > 0 a ramp: f changes linearly (a chirp with a
  # continuous phase) and the amplitude by a smoothstep, so neither position nor velocity
  # ever jumps (docs/engine.md "Vibration protocols"). Default: [] (none). Example:
  # protocol:
  #   - {at_s: 1.0, frequency_hz: 20, ramp_s: 0.5}
  #   - {at_s: 2.0, gamma: 2.0}
  #   - {at_s: 3.0, horizontal_amplitude_m: 1e-3, horizontal_frequency_hz: 15}
  protocol: []

granule:
  # N: number of granules (one of them becomes the intruder). Default: 180 (the paper's main
  # experiment); the wavelength tests: 600.
  # Allowed: integer in [1, 100000] that fits the initial lattice: columns =
  # floor(width_d0 / lattice_spacing_d0), rows = ceil(N / columns), and the top row must stay
  # below the ceiling (first row centre at A + d0).
  count: 600
  # d0: granule diameter [m]. Default: 1.5e-3 (paper). Allowed: [1e-6, 1].
  diameter_m: 1.5e-3
  # m0: granule mass [kg]. Default: 1.0e-5 (not in the paper; only mass ratios matter).
  # Allowed: [1e-12, 1000].
  mass_kg: 1.0e-5
  # q in the moment of inertia I = q m a^2, a = radius [-]. Default: 0.5 (uniform disk).
  # Allowed: (0, 1].
  inertia_factor: 0.5

initial:
  # Granules start on a square lattice of this spacing, in d0 [-]. Default: 2 (paper).
  # Allowed: > 1 (neighbours must not touch) and <= container.width_d0.
  lattice_spacing_d0: 2
  # Velocity components are uniform in [-speed_mps, speed_mps]; no spin [m/s].
  # Default: 0.1 (paper). Allowed: >= 0.
  speed_mps: 0.1
  # Seed of the initial velocities; the same scene and seed give the same run. Default: 1.
  # Allowed: integer in [0, 18446744073709551615]. The node's ~seed parameter overrides it.
  seed: 1

contact:
  # Collision parameters (paper Table I). For each kind of contact:
  #   mu:    Coulomb friction coefficient [-]. Allowed: [0, 10].
  #   beta0: maximum tangential restitution [-]. Allowed: [-1, 1].
  #   e0:    slope of the normal restitution, Eq. 5: e(v) = 1 - e0 (v/v0)^0.2, clamped to
  #          [0, 1] [-]. Allowed: [0, 1] (both restitution models).
  # Granule with granule. Defaults: mu 0.2, beta0 0.0, e0 0.4 (paper).
  granule_granule:
    mu: 0.2
    beta0: 0.0
    e0: 0.4
  # Granule with floor, ceiling and side walls. Defaults: mu 0.2, beta0 0.0, e0 0.2 (paper).
  granule_wall:
    mu: 0.2
    beta0: 0.0
    e0: 0.2
  # Optional: the intruder's own contact parameters (not in the paper). When neither map is
  # given, intruder-granule contacts use granule_granule and intruder-wall contacts use
  # granule_wall. When one is given, the intruder uses its own values, and every key left out
  # (or the map left out) copies the corresponding granule value.
  # intruder_granule:
  #   mu: 0.2
  #   beta0: 0.0
  #   e0: 0.4
  # intruder_wall:
  #   mu: 0.2
  #   beta0: 0.0
  #   e0: 0.2
  # v0 of Eq. 5 [m/s]. Default: 1.0 (paper). Allowed: > 0.
  v0_mps: 1.0
  # Normal restitution: velocity_dependent (Eq. 5, the paper) or constant (e = 1 - e0 for
  # every impact, Eq. 5 at v = v0; cheaper, not the paper). Default: velocity_dependent.
  restitution: velocity_dependent

collapse:
  # Remedy against inelastic collapse:
  #   vcrit: the paper's rule only, e = 1 below v_crit_mps;
  #   tc:    v_crit rule plus the TC model of Luding and McNamara: e = 1 when either disk
  #          collided less than tc_s ago.
  # Default: tc (our remedy; the paper used vcrit, see the header). Allowed: vcrit, tc.
  model: tc
  # v_crit: collisions with a normal impact speed below this are elastic [m/s].
  # Default: 1e-6 (paper). Allowed: >= 0 (0 disables the rule).
  v_crit_mps: 1e-6
  # t_c: TC model contact duration [s]. Default: 3e-6 (where the observables are the
  # paper's rule's, docs/tradeoff.md). Allowed: > 0 with model tc, >= 0 (unused) with vcrit.
  tc_s: 3e-6
  # Smooth TC collisions in a burst: while a disk of a collision has taken part in more than
  # 1000 events within 1 ms, a collision within tc_s of its previous one is also frictionless
  # (no tangential impulse), so it dissipates nothing (the TC model's idea: no dissipation
  # within the contact duration). Without it a disk wedged in a floor-wall corner trades spin
  # and motion between the two at 1e9 collisions per second, and mu above 2 is not carried
  # (docs/engine.md, "Frictional corners"). A bed without bursts (the main scene, steady
  # state) is bit-identical either way. Default: true. Allowed: true, false.
  tc_smooth: true
  # Minimum normal rebound speed [m/s]: a collision whose rebound would be slower separates
  # at this speed (e_eff = max(e, v_rebound / v_impact); energy is added only below it). A bed
  # pressed into a crystal on the floor (Gamma around 2, or 5), resting on it (Gamma <= 1)
  # or landing as a dense lattice makes Zeno cascades that TC alone does not stop; 1e-2
  # carries them and moves no observable beyond its error (docs/engine.md lists the scenes
  # it does not carry; docs/tradeoff.md). Default: 1e-2. Allowed: [0, 1] (0: off).
  v_rebound_mps: 1e-2
  # Jammed contacts: when a collapse rule (TC or the minimum rebound) acts on a slow
  # collision (below 2 max(v_rebound, 1e-2 m/s), or any speed in a burst of > 1000 events of
  # a disk within 1 ms) in which a disk touches another disk or a wall on the side it would
  # rebound towards (a ring of disks filling a periodic box, a pile pressed by the floor), the
  # touching disks the impulse reaches are resolved at once as one plastic, frictionless
  # cluster instead of sending the rebound around the solid. Only such collisions change; the
  # main scene takes clusters in about 1 seed in 8, at its first landing, and no observable
  # moves beyond its error (docs/tradeoff.md). Default: true. Allowed: true, false.
  jam_clusters: true
  # Rest state [m/s]: while the floor accelerates at most at g (Gamma <= 1, no horizontal
  # shaking), a bed whose every disk is slower than this relative to the floor (now and as it
  # left its last collision; spin as omega * radius) at 5 checks 10 ms apart is frozen onto
  # the floor: it rides the floor rigidly and costs no events until a vibration change, an
  # insertion or a removal wakes it. Must exceed the minimum rebound's buzz (up to 1.8e-2
  # m/s with v_rebound_mps 1e-2). Driven beds (Gamma > 1) never check: bit-identical to 0.
  # Default: 3e-2. Allowed: [0, 1] (0: off).
  rest_speed_mps: 3e-2

intruder:
  # The one-entry shorthand of `intruders:` (config/main_experiment.yaml documents both).
  # enabled: false: no intruder (the wavelength tests have none); the keys below are then
  # unused, but still checked. Default (the section given): true.
  enabled: false
  # t0: at this time one granule is removed and the intruder is created at rest [s].
  # If the spot overlaps a disk, insertion waits until it is free. Default: 0.6 (paper).
  # Allowed: >= 0.
  insert_time_s: 0.6
  # d_I / d0: intruder diameter [-]. Default: 15 (paper Fig. 1; the paper's grid is 1, 3,
  # ..., 23). Allowed: >= 0.1, and the intruder must fit the box: < container.width_d0, and
  # <= container.width_d0 - 1 with periodic_x.
  diameter_ratio: 15
  # m_I / m0: intruder mass [-]. Default: 1 (paper Fig. 1; the grid is 1, 2, 4, 8).
  # Allowed: [1e-3, 1e4] (the carried range).
  mass_ratio: 1
  # Intruder centre height above the mean floor position, in d0 [-], horizontally centred.
  # Default: 40 (paper). Allowed: > 0, with the intruder's bottom above the floor's highest
  # position (height_d0 - diameter_ratio/2 > A/d0) and its top below the ceiling.
  height_d0: 40

run:
  # Length of a run in simulated time [s]. Default: 2.0 (the paper's main experiment); the
  # wavelength tests integrate h(x) over 10 s. Allowed: > 0.
  duration_s: 10.0

numerics:
  # A floor contact is declared when the gap is below this [m]. Default: 1e-14.
  # Allowed: (0, 1e-6].
  floor_tolerance_m: 1e-14
  # Collapse watchdog: the run stops with an error, instead of hanging, when one disk takes
  # part in more than this many events within one millisecond of simulated time (a Zeno
  # cascade) [-]. Counted per disk, so it fires after a bounded number of events whatever N.
  # Default: 20000 (largest legitimate peaks measured: 3840 at Gamma = 1, 4863 in main-scene
  # seed 1327). Allowed: [1, 1e9].
  max_events_per_disk_per_ms: 20000

output:
  # Sampling rates of ~intruder/state and ~bed_state, in simulated time, so that what is
  # recorded does not depend on how fast the machine was [Hz].
  # ~intruder/state. Default: 100. Allowed: (0, 1e6].
  intruder_rate_hz: 100.0
  # ~bed_state. Default: 30. Allowed: (0, 1e6].
  bed_state_rate_hz: 30.0
