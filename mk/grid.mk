# Occupancy grids from known poses: bag_to_map.py and its benchmark.
.PHONY: bench-grid grids

bench-grid: setup $(DATA)/fer-bc-ground-floor.bag ## benchmark bag_to_map.py on the whole FER bag against rosbag reading its scans and tf
	$(RUN) python3 bench/bench_bag_to_map.py --bag $(DATA)/fer-bc-ground-floor.bag

grids: setup data ## media/map_fer_grid.png, map_stage_grid.png (and map_intel.png, map_aces.png with ../shared/data/real) from bag_to_map.py
	@bash tools/make_grids.sh
