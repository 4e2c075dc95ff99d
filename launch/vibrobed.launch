<!--
  vibrobed: the vibrated granular bed in real time (docs/ros.md).

    roslaunch vibrobed vibrobed.launch rviz:=true
    roslaunch vibrobed vibrobed.launch record:=true bag:=/tmp/run.bag duration:=10
    roslaunch vibrobed vibrobed.launch replay:=true bag:=/tmp/run.bag rviz:=true

  A relative bag path is relative to ROS_HOME (default ~/.ros), the working directory
  roslaunch gives its nodes; pass an absolute path to write elsewhere.
-->
<launch>
  <!-- Every argument has a doc (roslaunch's ros-args option lists them). The
       ones that mean "nothing" default to "none" rather than "": roslaunch lists an argument
       whose default is "" under "Required Arguments", although it is not required. -->
  <arg name="scene" default="$(find vibrobed)/config/main_experiment.yaml"
       doc="YAML scene file (schema and every key: config/main_experiment.yaml)"/>
  <arg name="overrides" default="none"
       doc="'key=value; key=value' overrides of scene keys, e.g. 'vibration.gamma=4; granule.count=120'; none: no override"/>
  <arg name="preset" default="none"
       doc="accuracy preset applied before the overrides: accurate, default, fast or realtime (docs/tradeoff.md); none: the scene's values"/>
  <arg name="rviz" default="false" doc="true: start rviz with config/vibrobed.rviz"/>
  <arg name="record" default="false"
       doc="true: record (with the recorder argument's recorder, default rosbag record) /clock, ~intruder/state, ~intruders (every intruder, by id), ~bed_state, ~performance, ~run_info, ~vibration and /tf_static into the bag argument (the simulation waits for the recorder)"/>
  <arg name="recorder" default="rosbag"
       doc="with record:=true, the recorder: rosbag (rosbag record) or vibrobed (vibrobed_recorder: a subscriber queue of 100000 messages per topic instead of rosbag record's fixed 100, counts and reports every message it drops or loses and then exits 1; docs/ros.md, Soak)"/>
  <arg name="bag" default="vibrobed.bag"
       doc="bag file written by record:=true or played by replay:=true; a relative path is relative to ROS_HOME (default ~/.ros)"/>
  <arg name="seed" default="-1" doc="random seed of the initial state; -1: the scene's initial.seed"/>
  <arg name="real_time_factor" default="1.0"
       doc="simulated seconds per wall second; &lt;= 0: as fast as possible"/>
  <arg name="paused" default="false"
       doc="true: start paused at t = 0 (/clock, ~run_info and ~vibration are published from the start; ~unpause_physics starts the simulation)"/>
  <arg name="duration" default="0"
       doc="simulated seconds; &gt; 0: the node stops after this long and, with required, so does the launch (which closes the bag); 0: forever"/>
  <arg name="replay" default="false"
       doc="true: no simulation; rosbag play (publishing the clock) of the bag argument, markers rebuilt from ~bed_state"/>
  <arg name="marker_rate_hz" default="30" doc="~markers display rate [Hz of wall time], in (0, 1000]"/>
  <arg name="required" default="true"
       doc="true: the whole launch ends when the node ends (set false inside rostests)"/>
  <arg name="node_name" default="vibrobed" doc="name of the node: its topics are /NODE_NAME/..."/>
  <arg name="rosconsole_config" default="$(optenv ROSCONSOLE_CONFIG_FILE none)"
       doc="rosconsole (log4j properties) file for the node, passed as ROSCONSOLE_CONFIG_FILE, e.g. $(find vibrobed)/config/rosconsole_quiet.config; default: the environment's ROSCONSOLE_CONFIG_FILE; none: rosconsole's defaults"/>
  <arg name="rviz_args" default="none"
       doc="extra rviz command-line options (scripts/rviz_screenshot.sh passes the fullscreen one); none: no option"/>
  <!-- Below, "none" is passed on as "", which the node and rviz expect (inline evals: a helper
       arg with a value would be listed by roslaunch as a required argument). -->

  <param name="/use_sim_time" value="true"/>

  <group unless="$(arg replay)">
    <node name="$(arg node_name)" pkg="vibrobed" type="vibrobed_node" output="screen"
          required="$(arg required)">
      <env if="$(eval rosconsole_config not in ('', 'none'))" name="ROSCONSOLE_CONFIG_FILE"
           value="$(arg rosconsole_config)"/>
      <param name="scene" value="$(arg scene)"/>
      <param name="overrides" type="str" value="$(eval '' if overrides == 'none' else overrides)"/>
      <param name="preset" type="str" value="$(eval '' if preset == 'none' else preset)"/>
      <param name="seed" type="int" value="$(arg seed)"/>
      <param name="real_time_factor" type="double" value="$(arg real_time_factor)"/>
      <param name="paused" type="bool" value="$(arg paused)"/>
      <param name="duration" type="double" value="$(arg duration)"/>
      <param name="marker_rate_hz" type="double" value="$(arg marker_rate_hz)"/>
      <!-- with record:=true the simulation waits for rosbag record, so the bag holds every
           sample from the first one -->
      <param name="wait_for_subscribers" type="bool" value="$(arg record)"/>
    </node>

    <!-- SIGINT from roslaunch (Ctrl-C) makes rosbag close and index the bag and rename
         NAME.bag.active to NAME.bag; the kill timeout leaves it time to do so. -->
    <node if="$(eval record and recorder == 'rosbag')" name="record" pkg="rosbag" type="record" output="screen"
          args="-O $(arg bag) /clock /$(arg node_name)/intruder/state /$(arg node_name)/bed_state /$(arg node_name)/performance /$(arg node_name)/run_info /$(arg node_name)/vibration /$(arg node_name)/intruders /tf_static"/>
    <!-- the same topics into the same bag (NAME.active until closed), with vibrobed_recorder -->
    <node if="$(eval record and recorder == 'vibrobed')" name="record" pkg="vibrobed" type="vibrobed_recorder" output="screen">
      <param name="output" value="$(arg bag)"/>
      <param name="topics" value="/clock /$(arg node_name)/intruder/state /$(arg node_name)/bed_state /$(arg node_name)/performance /$(arg node_name)/run_info /$(arg node_name)/vibration /$(arg node_name)/intruders /tf_static"/>
    </node>
    <!-- any other recorder value: roslaunch stops with "arg 'recorder_must_be_rosbag_or_vibrobed' is not defined" -->
    <param if="$(eval record and recorder not in ('rosbag', 'vibrobed'))" name="recorder_must_be_rosbag_or_vibrobed"
           value="$(arg recorder_must_be_rosbag_or_vibrobed)"/>
  </group>

  <group if="$(arg replay)">
    <node name="$(arg node_name)" pkg="vibrobed" type="vibrobed_node" output="screen">
      <env if="$(eval rosconsole_config not in ('', 'none'))" name="ROSCONSOLE_CONFIG_FILE"
           value="$(arg rosconsole_config)"/>
      <param name="replay" type="bool" value="true"/>
      <param name="marker_rate_hz" type="double" value="$(arg marker_rate_hz)"/>
    </node>
    <!-- the bag's own /clock is not replayed: rosbag play publishes the clock itself -->
    <node name="play" pkg="rosbag" type="play" output="screen"
          args="--clock -d 1 $(arg bag) --topics /$(arg node_name)/bed_state /$(arg node_name)/intruder/state /$(arg node_name)/performance /$(arg node_name)/run_info"/>
  </group>

  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz"
        args="-d $(find vibrobed)/config/vibrobed.rviz $(eval '' if rviz_args == 'none' else rviz_args)"/>
</launch>
