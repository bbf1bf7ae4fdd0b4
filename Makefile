# Two commands on a fresh machine: `make run` (the main job) and `make test` (the tests).
# Everything lives in this checkout: .venv/ (pinned PyPI wheels) and colcon's build/ install/.
PYTHON ?= python3
VENV := .venv
REQUIREMENTS_STAMP := $(VENV)/.requirements-installed
BUILD_STAMP := install/.arms_cell-built
SOURCES := $(shell find arms_cell config urdf rviz foxglove resource -path resource/tf2_msgs -prune -o -type f \
                -not -name '*.pyc' -not -name '*.nbi' -not -name '*.nbc' -print 2>/dev/null) setup.py setup.cfg package.xml
# tf2_msgs (/tf, /tf_static) has no wheel: where the environment lacks it, it is built from
# resource/tf2_msgs into the same install/ (once, with the wheels of its requirements-build.txt).
TF2_MSGS := resource/tf2_msgs
TF2_MSGS_STAMP := install/.tf2_msgs-ready
TF2_MSGS_SOURCES := $(wildcard $(TF2_MSGS)/*.txt $(TF2_MSGS)/*.xml $(TF2_MSGS)/*.py $(TF2_MSGS)/msg/*.msg)
# Prints where tf2_msgs is imported from and succeeds if the environment (say, a sourced ROS 2
# install) has one; fails if it has none, or only the one built into this checkout's install/.
TF2_MSGS_ELSEWHERE = $(VENV)/bin/python -c 'import os, sys, tf2_msgs.msg; \
    where = os.path.realpath(tf2_msgs.__file__); own = os.path.realpath("install") + os.sep; \
    sys.exit(1) if where.startswith(own) else print(os.path.dirname(where))' 2>/dev/null
COLCON_BUILD := colcon --log-base log build --build-base build --install-base install --merge-install \
                --event-handlers console_cohesion-
SHELL := /bin/bash
OUT ?= out

.PHONY: setup run test test-fast urdf config clean

setup: $(TF2_MSGS_STAMP) $(BUILD_STAMP)

$(REQUIREMENTS_STAMP): requirements.txt
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -r requirements.txt
	touch $@

# The message-only CMake package is built against the venv alone (its prefix holds the ROS
# wheels' CMake packages and ament index), after the wheels' exported paths are fixed.
$(TF2_MSGS_STAMP): $(REQUIREMENTS_STAMP) $(TF2_MSGS_SOURCES)
	@set -eo pipefail; mkdir -p install; \
	if where=$$($(TF2_MSGS_ELSEWHERE)); then \
	    echo "tf2_msgs: the environment's ($$where) is used; $(TF2_MSGS) is not built"; \
	    echo "environment: $$where" > $@; \
	else \
	    echo "tf2_msgs: not in the environment; building $(TF2_MSGS) into install/"; \
	    for tool in cmake c++; do command -v $$tool >/dev/null || \
	        { echo "tf2_msgs: building it needs $$tool (apt-get install cmake g++)" >&2; exit 1; }; done; \
	    $(VENV)/bin/pip install --quiet -r $(TF2_MSGS)/requirements-build.txt; \
	    $(VENV)/bin/python $(TF2_MSGS)/fix_cmake_exports.py; \
	    venv=$$(cd $(VENV) && pwd -P); source $(VENV)/bin/activate; \
	    AMENT_PREFIX_PATH=$$venv CMAKE_PREFIX_PATH=$$venv \
	        $(COLCON_BUILD) --base-paths $(TF2_MSGS) --packages-select tf2_msgs; \
	    test -f install/share/tf2_msgs/msg/TFMessage.msg || \
	        { echo "tf2_msgs: colcon installed no install/share/tf2_msgs/msg/TFMessage.msg" >&2; exit 1; }; \
	    echo "built: $(TF2_MSGS)" > $@; \
	fi

# arms_cell alone (colcon does not look for packages inside a package's directory, so it never
# finds resource/tf2_msgs from here; --packages-select says so all the same).
$(BUILD_STAMP): $(REQUIREMENTS_STAMP) $(SOURCES) | $(TF2_MSGS_STAMP)
	source $(VENV)/bin/activate && $(COLCON_BUILD) --base-paths . --packages-select arms_cell
	touch $@

run: setup
	source ./env.sh && cell --experiment 2 --out $(OUT)/experiment_2 --overwrite

test: setup
	source ./env.sh && python -m pytest -q test

# The unit tier: no process, no ROS graph, no soft bodies, no whole-cell run (markers in setup.cfg).
test-fast: setup
	source ./env.sh && python -m pytest -q test -m "not integration and not slow"

urdf: $(REQUIREMENTS_STAMP)
	$(VENV)/bin/python -m arms_cell.model.urdf_gen

config: $(REQUIREMENTS_STAMP)
	$(VENV)/bin/python -m arms_cell.config.document --write
	$(VENV)/bin/python -m arms_cell.study.docs_tables --write

clean:
	rm -rf build install log

# The guide: `make docs` (= `make config`) rewrites every generated block of README.md and
# docs/*.md (the parameter and topic tables, and the figures of docs/data/ and the committed
# studies; tests check them); `make docs-data` re-runs the in-process runs of docs/data/runs/
# those figures come from (then `make docs`).
.PHONY: docs docs-data docs-faults
docs: config

docs-data: setup
	source ./env.sh && python -m arms_cell.study.docs_tables --run

# The fault matrix's figures for docs/troubleshooting.md (every row a whole cell, ~8 min); then `make docs`.
docs-faults: setup
	echo "# Measured $$(date -u +%F) by make docs-faults (test/test_fault_matrix.py), $$(nproc) cores" > docs/data/faults.jsonl
	source ./env.sh && ARMS_CELL_FAULT_RECORD=$(CURDIR)/docs/data/faults.jsonl python -m pytest -q test/test_fault_matrix.py
