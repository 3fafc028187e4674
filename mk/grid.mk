# Occupancy grids from known poses: bag_to_map.py and its benchmark.
.PHONY: bench-grid grid-fer

bench-grid: $(DATA)/fer-bc-ground-floor.bag ## benchmark bag_to_map.py on the whole FER bag against rosbag reading its scans and tf
	@[ -f $(WS)/devel/setup.bash ] || $(MAKE) --no-print-directory setup
	$(RUN) python3 bench/bench_bag_to_map.py --bag $(DATA)/fer-bc-ground-floor.bag

grid-fer: $(DATA)/fer-bc-ground-floor.bag ## occupancy grid of the FER bag: data/fer_grid.{pgm,yaml,png}
	$(RUN) scripts/bag_to_map.py $(DATA)/fer-bc-ground-floor.bag -o $(DATA)/fer_grid
