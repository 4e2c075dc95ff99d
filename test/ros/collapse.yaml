# rostest scene that must collapse: perfectly inelastic contacts (constant e = 1 - e0 = 0)
# without any collapse remedy (v_crit = 0, no TC model, no minimum rebound) make the event rate explode at the
# first landing, so the engine's watchdog throws a CollapseError. The node must report it
# once, pause, and stay alive for its services.
name: ros_test_collapse
container: {width_d0: 20}
granule: {count: 60}
intruder: {enabled: false}
contact:
  granule_granule: {e0: 1.0}
  granule_wall: {e0: 1.0}
  restitution: constant
collapse: {model: vcrit, v_crit_mps: 0, v_rebound_mps: 0}
numerics: {max_events_per_disk_per_ms: 100}
