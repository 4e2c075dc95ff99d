# Private parameters of vibrobed_manipulation_controller for the demo
# (launch/manipulation_demo.launch loads them; docs/manipulation_controller.md lists every
# parameter with its unit, default and range). The launch file sets mode, duration, eval_s,
# open_switch_s, target_x_d0 and result_file from its arguments.
# Namespace of the bed node whose topics, services and action the controller uses.
bed: /vibrobed
# Intruder ids (the scene's list order): A is placed, B should stay free.
a_id: 0
b_id: 1
# Enter the hold within this distance of the target [d0] (lambda/4, lambda = 30 d0 at 10 Hz).
tolerance_d0: 7.5
# Leave the hold only beyond this distance [d0] (hysteresis; 8 d0 made the controller chatter
# in the first study, docs/manipulation_controller.md).
release_d0: 10.0
# "free" setting: the paper's main experiment, where both intruders wander [Hz], [-].
free_frequency_hz: 10.0
free_gamma: 3.6
# "hold" setting [Hz], [-]: chosen by measurement (docs/manipulation_controller.md).
hold_frequency_hz: 80.0
hold_gamma: 5.0
# A's x is averaged over this much sim time before the decision [s] (half a free period).
filter_s: 0.05
# Enter the hold at the first (filtered) sample within the tolerance [s]: every delay lets A
# coast on, further out.
enter_debounce_s: 0.0
# Leave the hold only after A has been beyond release_d0 this long [s] (two free periods).
leave_debounce_s: 0.2
