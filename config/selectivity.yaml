# vibrobed scene: the selectivity bed of `vibrobed select` (docs/manipulation.md). Only the
# keys that differ from the defaults (every key, unit and range: config/main_experiment.yaml).
# Twice the paper's main box at the same depth: W = 60 d0 and N = 360 granules are 6 layers,
# as W = 30 d0 with N = 180; two intruders fit side by side, half a box apart.
name: selectivity
container:
  # W / d0 [-]: room for two intruders of up to 23 d0 and a trough between them.
  width_d0: 60
granule:
  # N [-]: 6 layers over W = 60 d0, the paper's depth.
  count: 360
# The types are replaced by `vibrobed select --pairs`; x, insertion time and height are kept.
intruders:
  # A: a quarter box from the seam [d0]; inserted at t0 = 0.6 s (the paper's), 40 d0 up.
  - {x_d0: 15, insert_time_s: 0.6, height_d0: 40}
  # B: three quarters [d0].
  - {x_d0: 45, insert_time_s: 0.6, height_d0: 40}
