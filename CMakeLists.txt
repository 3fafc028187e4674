cmake_minimum_required(VERSION 3.0.2)
project(lab3_0036465831)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)

catkin_python_setup()

add_message_files(FILES ChaserStatus.msg)
generate_messages(DEPENDENCIES std_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs)

catkin_install_python(PROGRAMS
  scripts/autopilot.py
  scripts/bag_recover.py
  scripts/bag_tf_tree.py
  scripts/bag_to_map.py
  scripts/laserscan_to_points.py
  scripts/laserscan_to_points_task3.py
  scripts/process_turtle_chase.py
  scripts/stage_sim.py
  scripts/teleop_keyboard.py
  scripts/trajectory_visualization.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
)

install(DIRECTORY bags launch media rviz worlds
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}
)

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Every integration suite in test/ is a rostest: one .test file per behaviour.
  file(GLOB LAB3_ROSTESTS RELATIVE ${PROJECT_SOURCE_DIR} test/*.test)
  foreach(rostest_file ${LAB3_ROSTESTS})
    add_rostest(${rostest_file})
  endforeach()
endif()
