# Tasks 3 and 4: the laser nodes' benchmark on the FER stand-in bag.
.PHONY: bench-laser

bench-laser: $(DATA)/fer-bc-ground-floor.bag ## benchmark laserscan_to_points: per-scan cost vs laser_geometry + tf2, fastest lossless replay rate
	@[ -f $(WS)/devel/setup.bash ] || $(MAKE) --no-print-directory setup
	$(RUN) python3 bench/bench_laserscan.py --bag $(DATA)/fer-bc-ground-floor.bag
