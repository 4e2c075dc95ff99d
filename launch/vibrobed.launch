<!--
  vibrobed: the vibrated granular bed in real time (docs/ros.md).

    roslaunch vibrobed vibrobed.launch rviz:=true
    roslaunch vibrobed vibrobed.launch record:=true bag:=/tmp/run.bag duration:=10
    roslaunch vibrobed vibrobed.launch replay:=true bag:=/tmp/run.bag rviz:=true

  A relative bag path is relative to ROS_HOME (default ~/.ros), the working directory
  roslaunch gives its nodes; pass an absolute path to write elsewhere.
-->
<launch>
  <!-- YAML scene (schema: config/main_experiment.yaml) -->
  <arg name="scene" default="$(find vibrobed)/config/main_experiment.yaml"/>
  <!-- "key=value; key=value" overrides of scene keys, e.g. "vibration.gamma=4" -->
  <arg name="overrides" default=""/>
  <!-- accuracy preset: accurate | default | fast | realtime (docs/tradeoff.md); "" = the scene's -->
  <arg name="preset" default=""/>
  <!-- start rviz with config/vibrobed.rviz -->
  <arg name="rviz" default="false"/>
  <!-- rosbag record of /clock and the state topics into $(arg bag) -->
  <arg name="record" default="false"/>
  <arg name="bag" default="vibrobed.bag"/>
  <!-- >= 0 replaces the scene's initial.seed -->
  <arg name="seed" default="-1"/>
  <!-- simulated seconds per wall second; <= 0 as fast as possible -->
  <arg name="real_time_factor" default="1.0"/>
  <arg name="paused" default="false"/>
  <!-- simulated seconds; > 0: the node stops after this long (and, being required, so does
       the launch, which closes the bag) -->
  <arg name="duration" default="0"/>
  <!-- replay:=true: no simulation; rosbag play (publishing the clock) of $(arg bag), markers rebuilt
       from ~bed_state -->
  <arg name="replay" default="false"/>
  <arg name="marker_rate_hz" default="30"/>
  <!-- the whole launch ends when the node ends (set false inside rostests) -->
  <arg name="required" default="true"/>
  <arg name="node_name" default="vibrobed"/>
  <!-- a rosconsole (log4j properties) file for the node, passed as ROSCONSOLE_CONFIG_FILE,
       e.g. $(find vibrobed)/config/rosconsole_quiet.config; "" = the environment's -->
  <arg name="rosconsole_config" default="$(optenv ROSCONSOLE_CONFIG_FILE)"/>
  <!-- extra rviz command-line options (scripts/rviz_screenshot.sh passes the fullscreen one) -->
  <arg name="rviz_args" default=""/>

  <param name="/use_sim_time" value="true"/>

  <group unless="$(arg replay)">
    <node name="$(arg node_name)" pkg="vibrobed" type="vibrobed_node" output="screen"
          required="$(arg required)">
      <env if="$(eval rosconsole_config != '')" name="ROSCONSOLE_CONFIG_FILE"
           value="$(arg rosconsole_config)"/>
      <param name="scene" value="$(arg scene)"/>
      <param name="overrides" type="str" value="$(arg overrides)"/>
      <param name="preset" type="str" value="$(arg preset)"/>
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
    <node if="$(arg record)" name="record" pkg="rosbag" type="record" output="screen"
          args="-O $(arg bag) /clock /$(arg node_name)/intruder/state /$(arg node_name)/bed_state /$(arg node_name)/performance /$(arg node_name)/run_info"/>
  </group>

  <group if="$(arg replay)">
    <node name="$(arg node_name)" pkg="vibrobed" type="vibrobed_node" output="screen">
      <env if="$(eval rosconsole_config != '')" name="ROSCONSOLE_CONFIG_FILE"
           value="$(arg rosconsole_config)"/>
      <param name="replay" type="bool" value="true"/>
      <param name="marker_rate_hz" type="double" value="$(arg marker_rate_hz)"/>
    </node>
    <!-- the bag's own /clock is not replayed: rosbag play publishes the clock itself -->
    <node name="play" pkg="rosbag" type="play" output="screen"
          args="--clock -d 1 $(arg bag) --topics /$(arg node_name)/bed_state /$(arg node_name)/intruder/state /$(arg node_name)/performance /$(arg node_name)/run_info"/>
  </group>

  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz"
        args="-d $(find vibrobed)/config/vibrobed.rviz $(arg rviz_args)"/>
</launch>
