# Stage (issue 7): re-record the committed exploration bag with the package's simulator.
.PHONY: stage-bag
STAGE_SPEEDUP ?= 2
STAGE_DURATION ?= 60

stage-bag: setup ## re-record bags/stage_exploration_<date>.bag (/tf, /base_scan) on an autopilot run
	@rm -f bags/stage_exploration_*.bag bags/stage_exploration_*.bag.active
	$(RUN) roslaunch $(PKG) stage.launch record:=true speedup:=$(STAGE_SPEEDUP) \
	  duration:=$(STAGE_DURATION) bag_prefix:=$(CURDIR)/bags/stage_exploration
	@ls bags/stage_exploration_*.bag >/dev/null 2>&1 \
	  || { echo "stage-bag: no bag was recorded" >&2; exit 1; }
	@$(RUN) rosbag info bags/stage_exploration_*.bag
