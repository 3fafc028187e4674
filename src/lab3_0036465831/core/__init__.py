"""The assignment's own logic: the chase (Task 1), the trajectory (Task 2), scan geometry
(Task 3), planar transforms (Task 4 d)) and the point map (Task 4 g)), without rospy."""
