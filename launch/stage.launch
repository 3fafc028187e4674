<launch>
  <!-- Tasks 2 m), 3 i), 4 h) with Stage: the simulator, the trajectory node and the mapping
       node in the fixed frame odom; the robot explores on its own (autopilot) or is driven
       with teleop_keyboard.py from another terminal (autopilot:=false).
       roslaunch lab3_0036465831 stage.launch rviz:=true
       roslaunch lab3_0036465831 stage.launch autopilot:=false rviz:=true
           then: rosrun lab3_0036465831 teleop_keyboard.py
       roslaunch lab3_0036465831 stage.launch gui:=false   (headless: as fast as it can)
       roslaunch lab3_0036465831 stage.launch gui:=false record:=true   (make stage-bag)
       roslaunch lab3_0036465831 stage.launch sim:=stage gui:=false   (the real stageros) -->
  <arg name="sim" default="lab3" doc="lab3: the package's stage_sim.py; stage: stage_ros's stageros"/>
  <arg name="world" default="$(find lab3_0036465831)/worlds/simple_rps.world" doc="Stage world file"/>
  <arg name="gui" default="true"
       doc="false: the simulator without its window (stageros -g), unpaced: as fast as it can"/>
  <arg name="speedup" default="1" doc="sim seconds per wall second with gui:=true (sim:=lab3 only)"/>
  <arg name="autopilot" default="true" doc="drive the robot on an exploration tour"/>
  <arg name="duration" default="60" doc="sim seconds the autopilot drives"/>
  <arg name="rviz" default="false" doc="start RViz with rviz/lab3_stage.rviz"/>
  <arg name="rviz_config" default="$(find lab3_0036465831)/rviz/lab3_stage.rviz" doc="RViz configuration"/>
  <arg name="record" default="false"
       doc="record /tf and /base_scan (rosbag record -o stage_exploration); the run ends when the autopilot is done"/>
  <arg name="bag_prefix" default="$(find lab3_0036465831)/bags/stage_exploration"
       doc="rosbag record -o prefix of the recording"/>
  <arg name="publish_cloud" default="false"
       doc="beyond the assignment: the map also as a sensor_msgs/PointCloud2 on points_cloud"/>

  <!-- Stage sets it too; set here so that every node starts on the simulator's clock. -->
  <param name="/use_sim_time" value="true"/>

  <!-- stageros's own name; -g (gui:=false) drops the window and with it the pacing. -->
  <node if="$(eval sim == 'lab3')" pkg="lab3_0036465831" type="stage_sim.py" name="stageros"
        args="$(eval '' if gui else '-g')" required="true">
    <param name="world" value="$(arg world)"/>
    <param name="speedup" value="$(arg speedup)"/>
  </node>
  <node if="$(eval sim == 'stage')" pkg="stage_ros" type="stageros" name="stageros"
        args="$(eval ('' if gui else '-g ') + world)" required="true"/>

  <!-- Task 2 m) -->
  <node pkg="lab3_0036465831" type="trajectory_visualization.py" name="trajectory_visualization"
        output="screen">
    <param name="fixed_frame_id" value="odom"/>
    <param name="robot_frame_id" value="base_link"/>
  </node>

  <!-- Task 4 h) -->
  <node pkg="lab3_0036465831" type="laserscan_to_points.py" name="laserscan_to_points"
        output="screen">
    <remap from="scan" to="base_scan"/>
    <param name="fixed_frame_id" value="odom"/>
    <param name="accumulate_points" value="true"/>
    <param name="accumulate_every_n" value="1"/>
    <param name="publish_cloud" value="$(arg publish_cloud)"/>
  </node>

  <node if="$(arg autopilot)" pkg="lab3_0036465831" type="autopilot.py" name="autopilot"
        required="$(arg record)" output="screen">
    <param name="world" value="$(arg world)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="exit_when_done" value="$(arg record)"/>
  </node>

  <!-- Task 4 h): only /tf and the LaserScan topic, with the prefix stage_exploration. -->
  <node if="$(arg record)" pkg="rosbag" type="record" name="record"
        args="-o $(arg bag_prefix) /tf /base_scan"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>
</launch>
