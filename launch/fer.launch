<launch>
  <!-- Tasks 2 to 4 on the FER bag: replay it with its clock, draw the trajectory and the
       laser points, accumulated into a map by default (Task 4 h), map_fer.png).
       roslaunch lab3_0036465831 fer.launch rviz:=true
       roslaunch lab3_0036465831 fer.launch accumulate_points:=false loop:=true rviz:=true
       roslaunch lab3_0036465831 fer.launch task3:=true start:=0   (Task 3: laser frame)
       With task3:=true the points are in the scan's own frame: set RViz's fixed frame to
       laser. -->
  <arg name="bag" default="$(find lab3_0036465831)/data/fer-bc-ground-floor.bag"
       doc="bag to play with --clock"/>
  <arg name="scan_topic" default="/scan_front" doc="the bag's LaserScan topic, remapped onto the nodes' scan (Task 3 g))"/>
  <arg name="rate" default="1.0" doc="playback speed factor (rosbag play --rate)"/>
  <arg name="start" default="25" doc="seconds of the bag to skip (the robot stands still for the first 25 s)"/>
  <arg name="loop" default="false" doc="replay the bag forever (rosbag play --loop); the nodes clear their markers on each restart"/>
  <arg name="clock_hz" default="$(eval 100.0 * float(arg('rate')) if float(arg('rate')) > 1.0 else 100.0)"
       doc="rosbag play --hz: clock messages per wall second; scaled with the rate so that the sim clock steps stay 10 ms (the scan node's tf lookup waits 0.2 s of sim time)"/>
  <arg name="play_args" default="" doc="more rosbag play options, e.g. '-u 60'"/>
  <arg name="task3" default="false" doc="run laserscan_to_points_task3.py (laser frame) instead of the Task 4 node"/>
  <arg name="fixed_frame_id" default="map" doc="world frame of the trajectory and the map"/>
  <arg name="robot_frame_id" default="base_link" doc="robot frame whose origin is traced"/>
  <arg name="accumulate_points" default="true" doc="accumulate the scans into a map (the node's own default is false)"/>
  <arg name="accumulate_every_n" default="50" doc="with accumulation, process every n-th scan"/>
  <arg name="voxel_size" default="0.0" doc="beyond the assignment: keep one map point per cell of this size (m); 0: off"/>
  <arg name="max_points" default="0" doc="beyond the assignment: bound on the map points; 0: unbounded"/>
  <arg name="publish_cloud" default="false" doc="beyond the assignment: also publish the points as a sensor_msgs/PointCloud2 on points_cloud"/>
  <arg name="rviz" default="false" doc="start RViz with rviz/lab3.rviz"/>
  <arg name="rviz_config" default="$(find lab3_0036465831)/rviz/lab3.rviz" doc="RViz configuration"/>

  <arg if="$(arg loop)" name="loop_option" value="--loop"/>
  <arg unless="$(arg loop)" name="loop_option" value=""/>

  <!-- Set before any node starts: every node then runs on the bag's clock. -->
  <param name="/use_sim_time" value="true"/>

  <!-- Wait for the laser node's subscriptions so that no scan of the start is lost. -->
  <node pkg="rosbag" type="play" name="bag_player"
        args="--clock --rate=$(arg rate) --hz=$(arg clock_hz) --start=$(arg start) --wait-for-subscribers $(arg loop_option) $(arg play_args) $(arg bag)"/>

  <node pkg="lab3_0036465831" type="trajectory_visualization.py" name="trajectory_visualization"
        output="screen">
    <param name="fixed_frame_id" value="$(arg fixed_frame_id)"/>
    <param name="robot_frame_id" value="$(arg robot_frame_id)"/>
  </node>

  <!-- Task 3 g): the node subscribes to scan; the FER bag's scans are on /scan_front. -->
  <node if="$(arg task3)" pkg="lab3_0036465831" type="laserscan_to_points_task3.py"
        name="laserscan_to_points" output="screen">
    <remap from="scan" to="$(arg scan_topic)"/>
  </node>
  <node unless="$(arg task3)" pkg="lab3_0036465831" type="laserscan_to_points.py"
        name="laserscan_to_points" output="screen">
    <remap from="scan" to="$(arg scan_topic)"/>
    <param name="fixed_frame_id" value="$(arg fixed_frame_id)"/>
    <param name="accumulate_points" value="$(arg accumulate_points)"/>
    <param name="accumulate_every_n" value="$(arg accumulate_every_n)"/>
    <param name="voxel_size" value="$(arg voxel_size)"/>
    <param name="max_points" value="$(arg max_points)"/>
    <param name="publish_cloud" value="$(arg publish_cloud)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>
</launch>
