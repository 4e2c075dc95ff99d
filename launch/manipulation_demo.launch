<!--
  The closed-loop manipulation demo (docs/manipulation_controller.md): vibrobed_node on
  config/manipulation_demo.yaml (W = 60 d0, two intruders) and vibrobed_manipulation_controller,
  which brings intruder A to target_x_d0 by switching the vibration between a "free" and a
  "hold" setting (mode:=closed), or runs the open-loop baseline protocol (mode:=open).

    roslaunch vibrobed manipulation_demo.launch rviz:=true
    roslaunch vibrobed manipulation_demo.launch duration:=60 real_time_factor:=0 seed:=3 \
        mode:=open result_file:=/tmp/open3.yaml

  The launch ends by itself (both nodes are required): the controller stops at sim time
  duration after writing result_file; the bed runs 2 s of sim time longer, so that it is still
  publishing when the controller takes its last sample, and ends the launch itself if the
  controller does not.
-->
<launch>
  <arg name="duration" default="60"
       doc="simulated seconds; the controller ends at this sim time and with it the launch (&gt; 0)"/>
  <arg name="seed" default="1" doc="random seed of the bed's initial state (&gt;= 0)"/>
  <arg name="mode" default="closed"
       doc="closed: switch between the free and the hold setting on A's distance to the target; open: the open-loop baseline (free until open_switch_s, then hold, through ~run_protocol)"/>
  <arg name="real_time_factor" default="1.0"
       doc="simulated seconds per wall second; &lt;= 0: as fast as possible (the study uses 0)"/>
  <arg name="rviz" default="false" doc="true: start rviz with config/vibrobed.rviz"/>
  <arg name="result_file" default="none"
       doc="YAML result file written by the controller at the end (tmp + rename); a relative path is relative to ROS_HOME (default ~/.ros); none: no file"/>
  <arg name="target_x_d0" default="45"
       doc="target x of intruder A, bed frame, in granule diameters d0, in [0, 60) for this scene"/>
  <arg name="eval_s" default="20"
       doc="evaluation window: success means A within the tolerance at every sample of the last eval_s simulated seconds"/>
  <arg name="open_switch_s" default="none"
       doc="open mode: simulated second at which the protocol switches from the free to the hold setting; none: duration - eval_s (the hold covers the evaluation window)"/>
  <arg name="scene" default="$(find vibrobed)/config/manipulation_demo.yaml"
       doc="YAML scene file (two intruders; keys: config/main_experiment.yaml)"/>

  <arg name="required" default="true"
       doc="true: the launch ends when either node ends (set false inside rostests)"/>
  <arg name="controller_prefix" default="none"
       doc="launch-prefix of the controller (e.g. 'gdb -ex run --args'; the rostest records its exit status with one); none: no prefix"/>

  <include file="$(find vibrobed)/launch/vibrobed.launch">
    <arg name="scene" value="$(arg scene)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="duration" value="$(eval float(duration) + 2.0)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="required" value="$(arg required)"/>
  </include>

  <node name="manipulation_controller" pkg="vibrobed" type="vibrobed_manipulation_controller"
        output="screen" required="$(arg required)"
        launch-prefix="$(eval '' if controller_prefix == 'none' else controller_prefix)">
    <rosparam command="load" file="$(find vibrobed)/config/manipulation_controller.yaml"/>
    <param name="mode" type="str" value="$(arg mode)"/>
    <param name="duration" type="double" value="$(arg duration)"/>
    <param name="eval_s" type="double" value="$(arg eval_s)"/>
    <param name="open_switch_s" type="double"
           value="$(eval float(duration) - float(eval_s) if open_switch_s == 'none' else float(open_switch_s))"/>
    <param name="target_x_d0" type="double" value="$(arg target_x_d0)"/>
    <param name="result_file" type="str" value="$(eval '' if result_file == 'none' else result_file)"/>
  </node>
</launch>
