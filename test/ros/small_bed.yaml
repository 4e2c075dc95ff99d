# rostest scene: a small bed without intruder (the tests insert one), sampled fast so that
# the floor's frequency and amplitude can be fitted from ~bed_state within one period.
name: ros_test_small_bed
container: {width_d0: 20, periodic_x: true}
granule: {count: 60}
intruder: {enabled: false}
output: {intruder_rate_hz: 100, bed_state_rate_hz: 200}
