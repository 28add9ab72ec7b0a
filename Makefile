# friwalk_socnav developer entry points (see README.md).
#
#   make test    lint + unit/node/packaging tests in .venv (creates .venv on first use)
#   make test-fast  the same without the tests marked slow (the long property-based hunts)
#   make demo    one scenario with the proposed method, results in out/demo
#   make results doc/results.md (compare, crowd, peers, frontier at N=100, seed 0; ~5 min)
#   make readme  regenerate the README's parameter tables from what the nodes declare
#   make build   colcon build of the ament_python package into ./build ./install ./log
#   make venv    (internal) create/refresh .venv; done by test and demo as needed
#   make clean   remove build outputs; `make distclean` also removes .venv
#
# Variables: TESTS='test/test_core_oval.py' runs those files instead of test/; WORKERS=0
# runs them in one process (default 2 workers);
# PYTEST_ARGS='-k oval -x' passes options to pytest; ALLOW_NO_TESTS=1 accepts
# pytest's exit code 5 (no test collected) as success, e.g. with a -k that selects nothing.

SHELL := /bin/bash
.DEFAULT_GOAL := help
.PHONY: help venv test test-fast demo results readme build clean distclean

VENV := .venv
VPY := $(VENV)/bin/python

# --- where ROS 2 comes from --------------------------------------------------------------
# With a system ROS 2 Jazzy sourced (ROS_DISTRO=jazzy and rclpy importable from
# /opt/ros/jazzy), .venv is made from that same interpreter with --system-site-packages and the
# ROS wheels are not installed. Otherwise (CI, a fresh machine) rclpy and the message packages
# come as pinned pip wheels (requirements-ros-wheels.txt) into a Python 3.11 venv.
SYSTEM_ROS_PREFIX ?= /opt/ros/jazzy
ifeq ($(ROS_DISTRO),jazzy)
SYSTEM_ROS_PY := $(shell for p in /usr/bin/python3 python3; do \
  if $$p -c 'import sys, rclpy; sys.exit(not rclpy.__file__.startswith("$(SYSTEM_ROS_PREFIX)/"))' \
  >/dev/null 2>&1; then command -v $$p; break; fi; done)
endif
ifneq ($(SYSTEM_ROS_PY),)
MODE := system-ros
VENV_PY := $(SYSTEM_ROS_PY)
VENV_FLAGS := --system-site-packages
REQS := requirements.txt
else
MODE := ros-wheels
VENV_PY := $(shell command -v python3.11 || command -v python3)
VENV_FLAGS :=
REQS := requirements.txt requirements-ros-wheels.txt
endif

# The venv is (re)installed only when this stamp is older than what it is made from.
STAMP := $(VENV)/.installed-$(MODE)

# Hypothesis profile of the tests (test/conftest.py): 'ci', deterministic, unless the
# environment says otherwise (FRIWALK_HYPOTHESIS_PROFILE=dev make test: new cases each run).
FRIWALK_HYPOTHESIS_PROFILE ?= ci
TESTS ?= test/
# Test workers (pytest-xdist): one per core of the 2-core CI machine. A test file stays on one
# worker (--dist loadfile), so module fixtures are built once. WORKERS=0 runs in one process.
WORKERS ?= 2
XDIST := $(if $(filter 0,$(WORKERS)),,-n $(WORKERS) --dist loadfile)

# Environment of the tests and the demo. AMENT_PREFIX_PATH gets .venv so that
# ament_index_python finds the ROS wheels' share/ and this package's share/ (linked below).
RUN_ENV := ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST RMW_IMPLEMENTATION=rmw_fastrtps_cpp \
  MPLBACKEND=Agg FRIWALK_HYPOTHESIS_PROFILE=$(FRIWALK_HYPOTHESIS_PROFILE) AMENT_PREFIX_PATH=$(CURDIR)/$(VENV)$(if $(AMENT_PREFIX_PATH),:$(AMENT_PREFIX_PATH))

help:
	@sed -n '3,15p' Makefile | sed 's/^# \{0,1\}//'

venv: $(STAMP)

# How this package goes into .venv, and why this way:
# setup.cfg must send the executables to lib/friwalk_socnav ([develop] script_dir,
# [install] install_scripts), where `ros2 run` looks for them in a colcon install. Those two
# sections are read only by the legacy `setup.py develop` / `setup.py install` commands.
# A plain `pip install -e .` has no pyproject.toml to go by, so pip 23/24 takes the legacy
# `setup.py develop` path whenever setuptools and wheel are importable (always the case here,
# and with a system ROS's python3-setuptools/python3-wheel): the five console scripts then land
# in .venv/lib/friwalk_socnav and .venv/bin/friwalk-<exe> does not exist. Without wheel, the
# editable build fails outright ('invalid command bdist_wheel', setuptools 65.5 < 70.1).
# --use-pep517 makes pip build a PEP 660 editable wheel instead; pip itself then writes the
# console scripts into .venv/bin from the entry points, and setup.cfg does not apply; on PATH
# they carry the package prefix (.venv/bin/friwalk-planner, ...; setup.py says why). Editable:
# code changes need no reinstall (new top-level packages do: `rm .venv/.installed-*`).
# --no-build-isolation builds with the pinned setuptools/wheel of requirements.txt already in
# the venv rather than whatever setuptools the index serves that day, and works offline.
# (Installing from a copy without setup.cfg would work too but is not editable; colcon is
# unaffected: it runs `setup.py install`, which honours setup.cfg, see test_package_layout.py.)
# Finally share/friwalk_socnav in .venv links package.xml, LICENSE, config/, bags/ and launch/
# of the source tree, like colcon's --symlink-install, so get_package_share_directory() works
# in .venv too.
$(STAMP): requirements.txt requirements-ros-wheels.txt setup.py setup.cfg
	@set -e; \
	if [ -e $(VENV) ] && { [ "$$(cat $(VENV)/.mode 2>/dev/null)" != "$(MODE)" ] || \
	    ! $(VPY) -c '' >/dev/null 2>&1; }; then \
	  echo ">>> $(VENV) was made for another setup or is broken: recreating it"; rm -rf $(VENV); fi; \
	if [ ! -e $(VENV) ]; then \
	  if [ -z "$(VENV_PY)" ]; then echo "no python3.11 or python3 found" >&2; exit 1; fi; \
	  echo ">>> creating $(VENV) with $(VENV_PY) $(VENV_FLAGS) ($(MODE))"; \
	  $(VENV_PY) -m venv $(VENV_FLAGS) $(VENV); \
	fi; \
	echo "$(MODE)" > $(VENV)/.mode; \
	touch $(VENV)/COLCON_IGNORE; \
	echo ">>> installing pinned requirements: $(REQS) (about a minute on a fresh machine)"; \
	$(VPY) -m pip install -q $(addprefix -r ,$(REQS)); \
	echo ">>> installing friwalk_socnav (editable) into $(VENV)"; \
	$(VPY) -m pip install -q --no-deps --no-build-isolation --use-pep517 -e .; \
	share=$(VENV)/share; \
	mkdir -p $$share/ament_index/resource_index/packages $$share/friwalk_socnav; \
	touch $$share/ament_index/resource_index/packages/friwalk_socnav; \
	for f in package.xml LICENSE config bags launch; do ln -sfn $(CURDIR)/$$f $$share/friwalk_socnav/$$f; done; \
	for exe in planner simulator evaluate benchmark replay; do \
	  [ -x $(VENV)/bin/friwalk-$$exe ] || { echo "$(VENV)/bin/friwalk-$$exe is missing" >&2; exit 1; }; done; \
	rm -f $(VENV)/.installed-*; touch $@

test: venv
	@$(RUN_ENV) $(VPY) -m pytest $(TESTS) -q $(XDIST) $(PYTEST_ARGS); rc=$$?; \
	if [ $$rc -eq 5 ]; then \
	  if [ "$(ALLOW_NO_TESTS)" = 1 ]; then echo "make test: no test collected (ALLOW_NO_TESTS=1)"; exit 0; fi; \
	  echo "make test: pytest collected no test (exit 5); set ALLOW_NO_TESTS=1 if intended" >&2; \
	fi; exit $$rc

# test-fast takes a third worker unless WORKERS is given: its tests are mostly node tests that
# wait on DDS discovery and the planner's timers, so two workers leave the cores half idle
# (measured on the 2-core machine: 100 s with 2, 81 s with 3).
FAST_WORKERS := $(if $(filter file,$(origin WORKERS)),3,$(WORKERS))

test-fast:
	@$(MAKE) --no-print-directory test WORKERS=$(FAST_WORKERS) PYTEST_ARGS="-m 'not slow' $(PYTEST_ARGS)"

demo: venv
	$(RUN_ENV) $(VPY) -m friwalk_socnav.cli.demo --scenario head_on --method proposed --out out/demo

# RESULTS_ARGS='--n 100 --seed 0 --crowd FILE' is passed to friwalk_socnav/cli/results.py.
results: venv
	$(RUN_ENV) $(VPY) -m friwalk_socnav.cli.results $(RESULTS_ARGS)

readme: venv
	$(RUN_ENV) $(VPY) -m friwalk_socnav.ros.parameter_tables README.md

build: venv
	$(VENV)/bin/colcon --log-base log build --base-paths . --build-base build --install-base install

clean:
	rm -rf build install log out .pytest_cache *.egg-info
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV)
