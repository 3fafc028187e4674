# Task 2: the trajectory node alone on the FER bag.
.PHONY: trajectory
TRAJECTORY_RATE ?= 1.0

trajectory: setup $(DATA)/fer-bc-ground-floor.bag ## replay the FER bag, draw the robot trajectory in RViz (TRAJECTORY_RATE=4 for faster)
	$(RUN) roslaunch $(PKG) trajectory.launch rviz:=true rate:=$(TRAJECTORY_RATE)
