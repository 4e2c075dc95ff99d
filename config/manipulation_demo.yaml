# vibrobed scene: the closed-loop manipulation demo (docs/manipulation_controller.md).
# The paper's bed made twice as wide: W = 60 d0, N = 360 granules (the same 6 layers as the
# paper's W = 30 d0, N = 180), periodic in x, f = 10 Hz, Gamma = 3.6 (the controller's "free"
# setting), with two intruders of different types inserted at 0.6 s: A (id 0), heavy and
# large, which the controller brings to a target x, and B (id 1), light and small, which
# should stay free. Only the keys that differ from the defaults are given; every key, its
# unit, default and range: config/main_experiment.yaml.

# Scene name, used in logs, run info and output file names [-].
name: manipulation_demo

container:
  # W / d0: inner width of the box in granule diameters [-] (default 30).
  width_d0: 60

granule:
  # N: number of granules, two of which become the intruders [-] (default 180).
  count: 360

# Two intruders (ids 0 and 1, in list order), each created at rest 40 d0 above the mean
# floor (height_d0 default) at insert_time_s [s] (default 0.6) and x_d0 (centre x / d0 [-],
# in [0, 60)); diameter_ratio d_I/d0 [-], mass_ratio m_I/m0 [-].
intruders:
  # A: heavy and large.
  - {diameter_ratio: 11, mass_ratio: 8, x_d0: 15, insert_time_s: 0.6}
  # B: light and small.
  - {diameter_ratio: 3, mass_ratio: 1, x_d0: 45, insert_time_s: 0.6}

run:
  # Length of a headless run in simulated time [s] (default 2; the node and the launch take
  # their own duration).
  duration_s: 10.0
