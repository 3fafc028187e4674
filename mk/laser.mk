# Tasks 3 and 4: the laser nodes' benchmark on the FER stand-in bag.
.PHONY: bench-laser

bench-laser: setup $(DATA)/fer-bc-ground-floor.bag ## benchmark laserscan_to_points: per-scan cost vs the numpy floor, map publish cost, replays at -r 20, 40, 80, a live 1M-point map
	$(RUN) python3 bench/bench_laserscan.py --bag $(DATA)/fer-bc-ground-floor.bag
