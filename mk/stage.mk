# Stage: re-record the committed exploration bag with the package's simulator.
# The bag and media/map_stage.png come from one autopilot run (tools/screenshot.py, under
# its own master and Xvfb), so that the committed pair always matches.
.PHONY: stage-bag

stage-bag: screenshot-stage ## re-record bags/stage_exploration_<date>.bag (/tf, /base_scan) with its screenshot
