<launch>
  <!-- Task 2: replay a bag with its clock and draw the robot trajectory from its tf.
       roslaunch lab3_0036465831 trajectory.launch rviz:=true
       roslaunch lab3_0036465831 trajectory.launch bag:=/path/x.bag start:=0 loop:=true
       play:=false plays nothing (Stage: play:=false fixed_frame_id:=odom). -->
  <arg name="play" default="true" doc="play the bag; false for a live source such as Stage"/>
  <arg name="bag" default="$(find lab3_0036465831)/data/fer-bc-ground-floor.bag"
       doc="bag to play with --clock"/>
  <arg name="rate" default="1.0" doc="playback speed factor (rosbag play --rate)"/>
  <arg name="start" default="25" doc="seconds of the bag to skip (the robot stands still for the first 25 s of the FER bag)"/>
  <arg name="loop" default="false" doc="replay the bag forever (rosbag play --loop)"/>
  <arg name="clock_hz" default="$(eval 100.0 * float(arg('rate')) if float(arg('rate')) > 1.0 else 100.0)"
       doc="rosbag play --hz: clock messages per wall second, scaled with the rate so that the sim clock steps stay 10 ms (the 30 Hz timer cannot tick more often than the clock)"/>
  <arg name="play_args" default="" doc="more rosbag play options, e.g. '-u 20'"/>
  <arg name="fixed_frame_id" default="map" doc="world frame the trajectory is drawn in"/>
  <arg name="robot_frame_id" default="base_link" doc="robot frame whose origin is traced"/>
  <arg name="rviz" default="false" doc="start RViz"/>
  <arg name="rviz_config" default="$(find lab3_0036465831)/rviz/lab3.rviz" doc="RViz configuration"/>

  <arg if="$(arg loop)" name="loop_option" value="--loop"/>
  <arg unless="$(arg loop)" name="loop_option" value=""/>

  <!-- Set before any node starts: every node then runs on the bag's clock. -->
  <param name="/use_sim_time" value="true"/>

  <node if="$(arg play)" pkg="rosbag" type="play" name="bag_player"
        args="--clock --rate=$(arg rate) --hz=$(arg clock_hz) --start=$(arg start) $(arg loop_option) $(arg play_args) $(arg bag)"/>

  <node pkg="lab3_0036465831" type="trajectory_visualization.py" name="trajectory_visualization"
        output="screen">
    <param name="fixed_frame_id" value="$(arg fixed_frame_id)"/>
    <param name="robot_frame_id" value="$(arg robot_frame_id)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>
</launch>
