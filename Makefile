# Two commands do everything on a fresh machine:
#   make demo   the KR5 reaches Example 1's pose through the whole node graph
#   make test   the whole test suite
# Each creates .venv and installs the pinned packages from PyPI first.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# DDS stays on this machine; the scripts reserve a ROS_DOMAIN_ID of their own.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: venv demo test bench lint clean

venv: $(STAMP)

$(STAMP): requirements.txt requirements-test.txt requirements-interfaces.txt setup.py setup.cfg \
		$(wildcard interfaces/*.sh interfaces/*/*.* interfaces/*/msg/* interfaces/*/srv/* interfaces/*/action/*)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip==26.3
	$(PY) -m pip install --quiet -r requirements-test.txt
	$(PY) -m pip install --quiet --no-deps --editable .
	# tf2_msgs and control_msgs, built with the rosidl generators (each skipped where it exists).
	interfaces/build_interfaces.sh $(PY)
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m graph_tools.demo --output results/example1

# pytest-xdist workers for `make test`: more than the 2 cores, as the process tests mostly wait
# (discovery, real time). The tests marked `serial` run after them in a pytest of their own, so
# no other test and no idle worker is beside them. `make test TEST_WORKERS=0` runs the rest serially too.
TEST_WORKERS ?= 4

test: $(STAMP)
	$(PY) -m pytest -n $(TEST_WORKERS) --dist worksteal -m 'not soak and not serial'
	# the tests that judge real time against a bound, afterwards in one process, with nothing beside them
	$(PY) -m pytest -m 'serial and not soak'

bench: $(STAMP)
	$(PY) -m benchmarks
	# the soak tests: a CPU hog on both cores during a 100 Hz run (test/test_cpu_overload.py)
	$(PY) -m pytest -m soak

lint: $(STAMP)
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) build install log results .pytest_cache .ruff_cache .hypothesis
