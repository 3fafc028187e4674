# make demo, the RViz screenshots and the submission archive.
.PHONY: screenshots screenshot-fer screenshot-stage submission check-submission
# RVIZ=1: RViz windows on $DISPLAY instead of an off-screen Xvfb.
RVIZ ?= 0
SCREENSHOT_OPTS := $(if $(filter 1 true yes,$(RVIZ)),--visible,)
SHOT_FER_RATE ?= 10
SHOT_STAGE_DURATION ?= 75
SHOT_STAGE_SPEEDUP ?= 4
# The Stage world explored (and whose walls the map is checked against).
SHOT_STAGE_WORLD ?= worlds/simple_rps.world

demo: setup data ## the whole assignment on the built-in data, step by step, and a summary (RVIZ=1: with RViz windows)
	@RVIZ=$(RVIZ) FER_RATE=$(SHOT_FER_RATE) STAGE_DURATION=$(SHOT_STAGE_DURATION) \
	  STAGE_SPEEDUP=$(SHOT_STAGE_SPEEDUP) bash tools/demo.sh

screenshots: screenshot-fer screenshot-stage ## media/map_fer.png and media/map_stage.png from RViz (re-records the Stage bag)

screenshot-fer: setup data ## media/map_fer.png: the whole FER bag mapped, captured from RViz
	$(RUN) python3 tools/screenshot.py fer $(SCREENSHOT_OPTS) --rate $(SHOT_FER_RATE)

screenshot-stage: setup ## media/map_stage.png and bags/stage_exploration_<date>.bag from one autopilot run
	$(RUN) python3 tools/screenshot.py stage $(SCREENSHOT_OPTS) --duration $(SHOT_STAGE_DURATION) \
	  --speedup $(SHOT_STAGE_SPEEDUP) --world $(SHOT_STAGE_WORLD) --record bags/stage_exploration

submission: setup ## build lab3_<JMBAG>.zip: the package as the assignment's submission section lists it
	$(RUN) python3 tools/make_submission.py

check-submission: submission ## check lab3_<JMBAG>.zip against the checklist, naming each missing or extra item
	$(RUN) python3 tools/check_submission.py $(PKG).zip
