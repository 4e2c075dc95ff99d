# rostest scene with an out-of-range value: the node must refuse it with one line and exit 1.
name: ros_test_bad
vibration: {gamma: -1}
