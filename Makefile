# Two commands on a fresh machine: `make run` (the main job) and `make test` (the tests).
# Everything lives in this checkout: .venv/ (pinned PyPI wheels) and colcon's build/ install/.
PYTHON ?= python3
VENV := .venv
REQUIREMENTS_STAMP := $(VENV)/.requirements-installed
BUILD_STAMP := install/.arms_cell-built
SOURCES := $(shell find arms_cell config urdf rviz foxglove resource -type f -not -name '*.pyc' 2>/dev/null) \
           setup.py setup.cfg package.xml
SHELL := /bin/bash
OUT ?= out

.PHONY: setup run test test-fast urdf config clean

setup: $(BUILD_STAMP)

$(REQUIREMENTS_STAMP): requirements.txt
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -r requirements.txt
	touch $@

$(BUILD_STAMP): $(REQUIREMENTS_STAMP) $(SOURCES)
	source $(VENV)/bin/activate && colcon --log-base log build --base-paths . \
	    --build-base build --install-base install --merge-install --event-handlers console_cohesion-
	touch $@

run: setup
	source ./env.sh && cell --experiment 2 --out $(OUT)/experiment_2

test: setup
	source ./env.sh && python -m pytest -q test

# The unit tier: no process, no ROS graph, no soft bodies, no whole-cell run (markers in setup.cfg).
test-fast: setup
	source ./env.sh && python -m pytest -q test -m "not integration and not slow"

urdf: $(REQUIREMENTS_STAMP)
	$(VENV)/bin/python -m arms_cell.model.urdf_gen

config: $(REQUIREMENTS_STAMP)
	$(VENV)/bin/python -m arms_cell.config.document --write

clean:
	rm -rf build install log
