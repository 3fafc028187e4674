<?xml version="1.0"?>
<package format="3">
  <name>lab3_0036465831</name>
  <version>0.1.0</version>
  <description>
    Laboratory assignment 3: bag analysis, laser sensor visualization and mapping
    with known poses. Turtle chase bag processing, a trajectory marker from tf, laser
    scans as points and an accumulated map, with stand-ins for the course's data and
    the Stage simulator.
  </description>
  <maintainer email="lab3@example.com">Lab 3 developers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_depend>std_msgs</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <build_export_depend>std_msgs</build_export_depend>

  <exec_depend>message_runtime</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rostopic</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>graphviz</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- What the assignment runs and this package stands in for where it does not exist:
       on Debian 12 (whose ROS sets ROS_DISTRO to Debian) there is no stage_ros,
       teleop_twist_keyboard, turtlesim or rqt_tf_tree; on a ROS distribution such as
       Noetic rosdep installs them (REP 149 conditions). -->
  <exec_depend condition="$ROS_DISTRO != Debian">stage_ros</exec_depend>
  <exec_depend condition="$ROS_DISTRO != Debian">teleop_twist_keyboard</exec_depend>
  <exec_depend condition="$ROS_DISTRO != Debian">turtlesim</exec_depend>
  <exec_depend condition="$ROS_DISTRO != Debian">rqt_tf_tree</exec_depend>

  <test_depend>laser_geometry</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>tf</test_depend>
  <test_depend>tf2_geometry_msgs</test_depend>
  <test_depend>tf2_sensor_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
