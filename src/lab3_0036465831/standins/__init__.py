"""Stand-ins for what Debian 12's ROS 1 lacks: Lab 2 chase recordings, the course's FER bag,
the Stage simulator with teleop, and the import of CARMEN laser logs."""
