# Task 1: Lab 2 style turtlesim chase recordings (data/, generated) and their processed bags
# (bags/, committed, as the assignment asks). The names are what tools/make_chase_bags.py
# derives from the seed (test/unit/standins/test_chase_recording.py checks that they agree).
CHASE_SEED := 1
CHASE_DURATION := 60
CHASE_SECOND_TURTLE := chase_second_turtle_2023-11-05-16-11-59
CHASE_MOUSE := chase_mouse_2023-11-05-16-41-59
CHASE_GENERATOR := tools/make_chase_bags.py src/$(PKG)/standins/chase_recording.py \
  src/$(PKG)/standins/turtlesim_model.py \
  src/$(PKG)/geometry.py src/$(PKG)/ros_io/msgs.py
CHASE_PROCESSOR := scripts/process_turtle_chase.py src/$(PKG)/core/chase.py \
  src/$(PKG)/ros_io/bagio.py

.PHONY: chase-bags
data: $(DATA)/$(CHASE_SECOND_TURTLE).bag $(DATA)/$(CHASE_MOUSE).bag

chase-bags: bags/$(CHASE_SECOND_TURTLE)_processed.bag bags/$(CHASE_MOUSE)_processed.bag ## (re)make the chase recordings in data/ and their processed bags in bags/

$(DATA)/$(CHASE_SECOND_TURTLE).bag: $(CHASE_GENERATOR) | setup
	$(RUN) python3 tools/make_chase_bags.py --kind second_turtle --seed $(CHASE_SEED) \
	  --duration $(CHASE_DURATION) --out-dir $(DATA)

$(DATA)/$(CHASE_MOUSE).bag: $(CHASE_GENERATOR) | setup
	$(RUN) python3 tools/make_chase_bags.py --kind mouse --seed $(CHASE_SEED) \
	  --duration $(CHASE_DURATION) --out-dir $(DATA)

bags/$(CHASE_SECOND_TURTLE)_processed.bag: $(DATA)/$(CHASE_SECOND_TURTLE).bag $(CHASE_PROCESSOR) | setup
	$(RUN) scripts/process_turtle_chase.py $< /turtle2/pose
	mkdir -p bags && mv $(DATA)/$(CHASE_SECOND_TURTLE)_processed.bag $@

bags/$(CHASE_MOUSE)_processed.bag: $(DATA)/$(CHASE_MOUSE).bag $(CHASE_PROCESSOR) | setup
	$(RUN) scripts/process_turtle_chase.py $< /mouse/pose
	mkdir -p bags && mv $(DATA)/$(CHASE_MOUSE)_processed.bag $@

.PHONY: bench-chase
bench-chase: setup ## process_turtle_chase.py against a process_bag_example.py-style copy on a 1 h chase: time and memory
	$(RUN) python3 bench/bench_process_turtle_chase.py
