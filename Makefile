# Two commands on a fresh machine: `make run` (the main job) and `make test` (the tests).
# Everything lives in this checkout: .venv/ (pinned PyPI wheels) and colcon's build/ install/.
PYTHON ?= python3
VENV := .venv
REQUIREMENTS_STAMP := $(VENV)/.requirements-installed
BUILD_STAMP := install/.arms_cell-built
SOURCES := $(shell find arms_cell config urdf rviz foxglove resource/arms_cell -type f \
                -not -name '*.pyc' -not -name '*.nbi' -not -name '*.nbc' -print 2>/dev/null) setup.py setup.cfg package.xml
# The message packages, built with colcon from the PyPI rosidl wheels (resource/rosidl_build)
# into the same install/: arms_cell_interfaces (the supervisor's decision, the ground truth)
# always, and tf2_msgs (/tf, /tf_static: it has no wheel) where the environment lacks it.
INTERFACES := resource/arms_cell_interfaces
TF2_MSGS := resource/tf2_msgs
ROSIDL_BUILD := resource/rosidl_build
INTERFACES_STAMP := install/.interfaces-built
INTERFACES_SOURCES := $(wildcard $(ROSIDL_BUILD)/* $(INTERFACES)/*.txt $(INTERFACES)/*.xml $(INTERFACES)/msg/*.msg \
                      $(TF2_MSGS)/*.txt $(TF2_MSGS)/*.xml $(TF2_MSGS)/msg/*.msg)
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

setup: $(INTERFACES_STAMP) $(BUILD_STAMP)

$(REQUIREMENTS_STAMP): requirements.txt
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -r requirements.txt
	touch $@

# The message-only CMake packages are built against the venv alone (its prefix holds the ROS
# wheels' CMake packages and ament index), after the wheels' exported paths are fixed.
$(INTERFACES_STAMP): $(REQUIREMENTS_STAMP) $(INTERFACES_SOURCES)
	@set -eo pipefail; mkdir -p install; packages="$(INTERFACES)"; \
	if where=$$($(TF2_MSGS_ELSEWHERE)); then \
	    echo "tf2_msgs: the environment's ($$where) is used; $(TF2_MSGS) is not built"; \
	else \
	    echo "tf2_msgs: not in the environment; building $(TF2_MSGS) into install/"; packages="$$packages $(TF2_MSGS)"; \
	fi; \
	for tool in cmake c++; do command -v $$tool >/dev/null || \
	    { echo "interfaces: building them needs $$tool (apt-get install cmake g++)" >&2; exit 1; }; done; \
	$(VENV)/bin/pip install --quiet -r $(ROSIDL_BUILD)/requirements.txt; \
	$(VENV)/bin/python $(ROSIDL_BUILD)/fix_cmake_exports.py; \
	venv=$$(cd $(VENV) && pwd -P); source $(VENV)/bin/activate; \
	AMENT_PREFIX_PATH=$$venv CMAKE_PREFIX_PATH=$$venv $(COLCON_BUILD) --base-paths $$packages; \
	for package in $$packages; do name=$$(basename $$package); \
	    ls install/share/$$name/msg/*.msg >/dev/null 2>&1 || \
	        { echo "interfaces: colcon installed no install/share/$$name/msg/*.msg" >&2; exit 1; }; done; \
	echo "built: $$packages" > $@

# arms_cell alone (colcon does not look for packages inside a package's directory, so it never
# finds resource/'s message packages from here; --packages-select says so all the same).
$(BUILD_STAMP): $(REQUIREMENTS_STAMP) $(SOURCES) | $(INTERFACES_STAMP)
	source $(VENV)/bin/activate && $(COLCON_BUILD) --base-paths . --packages-select arms_cell
	touch $@

run: setup
	source ./env.sh && cell --experiment 2 --out $(OUT)/experiment_2 --overwrite

# The slowest tests are listed at the end: where the suite's time goes.
test: setup
	source ./env.sh && python -m pytest -q test --durations=25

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
.PHONY: docs docs-data docs-faults docs-scorecard docs-studies
docs: config

docs-data: setup
	source ./env.sh && python -m arms_cell.study.docs_tables --run

# The scorecards of docs/scorecard.md: the package's own nodes on the standard set, in process
# (~6 min), and the example controller's, in the node graph (~30 min); then `make docs`.
docs-scorecard: setup
	source ./env.sh && score --runner process --out docs/data/scorecard/reference
	source ./env.sh && score --out docs/data/scorecard/pd_cutting_controller \
	    --node cutting_controller='python3 examples/pd_cutting_controller/pd_cutting_controller/node.py'
	rm -rf docs/data/scorecard/pd_cutting_controller/runs/*/{bag,logs,launcher.log}   # the card needs the summaries only

# The committed studies of docs/studies.md, results.md and camera.md, in process on 2 workers
# (~30 min in all on 2 cores, most of it the camera runs); rerunning resumes; then `make docs`.
STUDIES := small correction lost_line restraint pull_damping variations
docs-studies: setup
	source ./env.sh && for study in $(STUDIES); do \
	    sweep config/sweep_$$study.yaml --out docs/data/study_$$study --workers 2 || exit 1; done
	source ./env.sh && sweep config/sweep_example.yaml --out docs/study_example --workers 2

# The fault matrix's figures for docs/troubleshooting.md (every row a whole cell, ~8 min); then `make docs`.
docs-faults: setup
	echo "# Measured $$(date -u +%F) by make docs-faults (test/test_fault_matrix.py), $$(nproc) cores" > docs/data/faults.jsonl
	source ./env.sh && ARMS_CELL_FAULT_RECORD=$(CURDIR)/docs/data/faults.jsonl python -m pytest -q test/test_fault_matrix.py
