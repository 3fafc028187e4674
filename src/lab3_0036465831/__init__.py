"""lab3: bag analysis, laser sensor visualization and mapping (pure-Python library).

The modules here hold the package's logic without rospy: numpy arrays and plain values
in and out. The ROS nodes in scripts/ are thin adapters around them.
"""
