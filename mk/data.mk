# The stand-in fer-bc-ground-floor.bag, its ground truth, the answer sheet, real laser logs.
FER_BAG := $(DATA)/fer-bc-ground-floor.bag
FER_BAG_SOURCES := tools/make_fer_bag.py $(wildcard src/$(PKG)/standins/fer/*.py) \
  src/$(PKG)/ros_io/bagio.py src/$(PKG)/ros_io/msgs.py src/$(PKG)/geometry.py
.PHONY: fer-bag answers

data: $(FER_BAG)

fer-bag: $(FER_BAG) ## (re)generate data/fer-bc-ground-floor.bag and its floor plan when stale

# Also writes $(DATA)/fer-bc-ground-floor.walls.json and .png (the ground truth).
$(FER_BAG): $(FER_BAG_SOURCES) | setup
	@mkdir -p $(DATA)
	$(RUN) python3 tools/make_fer_bag.py --output $@

answers: setup $(FER_BAG) $(wildcard bags/stage_exploration_*.bag) ## write media/answers.md from the FER bag and the JMBAG in the package name
	$(RUN) python3 tools/make_answers.py --bag $(FER_BAG) --output media/answers.md

# Real laser data (not in the package): the Intel and ACES CARMEN logs, when present.
REAL_LOGS := ../shared/data/real
.PHONY: real-bags
real-bags: $(DATA)/intel-corrected.bag $(DATA)/aces-corrected.bag ## convert the Intel and ACES CARMEN logs (../shared/data/real) to bags in data/

$(DATA)/%-corrected.bag: tools/carmen_to_bag.py \
  src/$(PKG)/standins/carmen.py src/$(PKG)/standins/fer/mission.py src/$(PKG)/ros_io/msgs.py \
  | setup
	@[ -f $(REAL_LOGS)/$*-corrected.log.gz ] \
	  || { echo "real-bags: $(REAL_LOGS)/$*-corrected.log.gz is not here" >&2; exit 1; }
	@mkdir -p $(DATA)
	$(RUN) python3 tools/carmen_to_bag.py $(REAL_LOGS)/$*-corrected.log.gz $@
