# rostest scene: a small bed with an intruder inserted early (t0 = 0.05 s), so that
# ~intruder/state is present within a fraction of a second.
name: ros_test_small_intruder
container: {width_d0: 20, periodic_x: true}
granule: {count: 60}
intruder: {enabled: true, insert_time_s: 0.05, diameter_ratio: 5, mass_ratio: 2, height_d0: 30}
output: {intruder_rate_hz: 100, bed_state_rate_hz: 50}
