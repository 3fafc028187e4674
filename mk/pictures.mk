# The pictures: the tf trees of the FER bag and of the Stage recording
# (scripts/bag_tf_tree.py, shown in the answer sheet) and one chase plot per Lab 2
# recording (process_turtle_chase.py --plot).
TF_TREE_SOURCES := scripts/bag_tf_tree.py src/$(PKG)/reporting/tf_tree.py \
  src/$(PKG)/reporting/tf_tree_picture.py
STAGE_BAG = $(lastword $(sort $(wildcard bags/stage_exploration_*.bag)))
CHASE_PLOT_SOURCES := $(CHASE_PROCESSOR) src/$(PKG)/reporting/chase_plot.py

.PHONY: pictures tf-trees chase-plots
pictures: tf-trees chase-plots ## draw the tf trees and the chase plots into media/

tf-trees: media/tf_tree_fer.png $(if $(STAGE_BAG),media/tf_tree_stage.png) ## draw media/tf_tree_fer.png and media/tf_tree_stage.png (of the newest Stage recording, if any) with bag_tf_tree.py

# The answer sheet shows the two trees.
answers: tf-trees

media/tf_tree_fer.png: $(FER_BAG) $(TF_TREE_SOURCES) | setup
	$(RUN) scripts/bag_tf_tree.py $< -o $@

media/tf_tree_stage.png: $(STAGE_BAG) $(TF_TREE_SOURCES) | setup
	$(RUN) scripts/bag_tf_tree.py $(STAGE_BAG) -o $@

chase-plots: media/chase_second_turtle.png media/chase_mouse.png ## draw media/chase_second_turtle.png and media/chase_mouse.png with process_turtle_chase.py --plot

# The processed bag the script writes beside the recording, in data/, is generated data.
media/chase_second_turtle.png: $(DATA)/$(CHASE_SECOND_TURTLE).bag $(CHASE_PLOT_SOURCES) | setup
	$(RUN) scripts/process_turtle_chase.py $< /turtle2/pose --plot $@

media/chase_mouse.png: $(DATA)/$(CHASE_MOUSE).bag $(CHASE_PLOT_SOURCES) | setup
	$(RUN) scripts/process_turtle_chase.py $< /mouse/pose --plot $@
