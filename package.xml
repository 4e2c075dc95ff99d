<?xml version="1.0"?>
<package format="3">
  <name>vibrobed</name>
  <version>0.1.0</version>
  <description>
    Event-driven hard-disk simulation of a vibrofluidized granular bed, in real time,
    with intruder particles tossed on it (after "Intruder Dynamics on Vibrofluidized
    Granular Surfaces"). A ROS-free core engine, a headless command line and a ROS node.
  </description>
  <maintainer email="vibrobed@example.org">vibrobed developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>topic_tools</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <depend>fmt</depend>
  <depend>tbb</depend>
  <depend>libssl-dev</depend>
  <depend>hdf5</depend>
  <depend>libopenmpi-dev</depend>
  <build_depend>cli11</build_depend>

  <exec_depend>roslaunch</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>openmpi-bin</exec_depend>
  <exec_depend>python3-h5py</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>rapidcheck</test_depend>
  <test_depend>benchmark</test_depend>
</package>
