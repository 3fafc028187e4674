# The package's user interface. `make help` lists the targets.
SHELL := /bin/bash
export PATH := /usr/bin:/bin:/usr/sbin:/sbin:$(PATH)
PKG := $(shell sed -n 's:.*<name>\(.*\)</name>.*:\1:p' package.xml | head -1)
# Run a command in the sourced workspace.
RUN := bash tools/rosenv
DATA := data
# The catkin workspace, outside the package (tools/ws_path.sh says why).
WS := $(shell bash tools/ws_path.sh)

.DEFAULT_GOAL := help
.PHONY: help setup build test unit noetic rostest integration lint shell demo clean rename

help: ## list the targets
	@echo "lab3 ($(PKG)): make TARGET"
	@grep -hE '^[a-zA-Z0-9_.-]+:.*## ' $(MAKEFILE_LIST) \
	  | sed 's/^\([^:]*\):.*## \(.*\)/\1\t\2/' \
	  | awk -F'\t' '{printf "  %-18s %s\n", $$1, $$2}'

setup: ## install missing Debian ROS 1 packages, lay the catkin workspace and build it (idempotent)
	@bash tools/setup.sh

build: setup ## same as setup

test: setup data ## flake8, catkin_lint, Python 3.8 check, pytest, the Noetic lane, every rostest, integration; summary line (LAB3_SKIP_NOETIC=1: without the Noetic lane)
	@bash tools/run_tests.sh

unit: setup data ## only the pytest unit tests
	@STAGES=unit bash tools/run_tests.sh

noetic: setup data ## only the Noetic lane: the unit tests and the commands on Python 3.8 with ROS Noetic's numpy, matplotlib, Pillow, PyYAML (a venv from PyPI)
	@STAGES=noetic bash tools/run_tests.sh

rostest: setup data ## only the rostest suites (ROSTESTS="test/x.test" for some)
	@STAGES=rostest bash tools/run_tests.sh

integration: setup data ## only the integration tests (Xvfb, roscore, RViz, stage.launch)
	@STAGES=integration bash tools/run_tests.sh

lint: setup ## flake8, catkin_lint and the Python 3.8 check
	@STAGES="flake8 catkin_lint py38" bash tools/run_tests.sh

shell: setup ## open a shell in the sourced workspace (rosrun, roslaunch, rosbag)
	@echo "lab3 shell: workspace sourced; exit to leave"
	@bash --rcfile <(echo 'source ~/.bashrc 2>/dev/null; source env.sh; PS1="(lab3) $$PS1"') -i

rename: ## rename the package to lab3_JMBAG: make rename JMBAG=00xxxxxxxx
	@/usr/bin/python3 tools/rename_package.py "$(JMBAG)"
	@$(MAKE) --no-print-directory setup
	@# The processed bags and the answer sheet carry the package name: make them anew.
	@for t in chase-bags answers; do \
	  if $(MAKE) -n $$t >/dev/null 2>&1; then $(MAKE) --no-print-directory $$t || exit 1; fi; \
	done

clean: ## remove the workspace build and generated data (not the committed bags)
	rm -rf $(WS)/build $(WS)/devel $(DATA)

-include mk/*.mk
