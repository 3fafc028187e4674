# The bag readers' fuzz test: damaged bags (bits flipped, bytes overwritten, truncated, runs
# zeroed, record lengths overwritten, runs duplicated; plain, bz2 and lz4 chunks, unindexed
# and left open by a killed recorder; fixed seeds) through process_turtle_chase.py, and the
# bags, with an index and without, through bag_recover.py.
# make test runs a sample of it (test/unit/package/test_bag_fuzz.py).
.PHONY: fuzz
FUZZ_COUNT ?= 1000
FUZZ_FIRST_SEED ?= 0
FUZZ_RECOVER_COUNT ?= 1000

fuzz: setup ## fuzz the bag readers: FUZZ_COUNT (1000) damaged bags through process_turtle_chase.py, FUZZ_RECOVER_COUNT (1000) through bag_recover.py; prints the counts
	@# the driver imports process_turtle_chase.py's and bag_recover.py's main from scripts/
	$(RUN) bash -c 'PYTHONPATH=scripts:$$PYTHONPATH exec python3 test/bagfuzz.py --count $(FUZZ_COUNT) --first-seed $(FUZZ_FIRST_SEED) --recover-count $(FUZZ_RECOVER_COUNT)'
