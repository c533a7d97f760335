# owmr: the one entry point. `make help` lists the targets.
#
# Each layer adds its own rules in a fragment next to its sources, listed in
# LAYERS below in the order they are included. A fragment that takes part in `make test`
# appends a suite name to SUITES and defines the target `suite-NAME`, which
# builds what it needs and runs it. tests/run_suites.py runs every suite in
# order and prints the one closing line "N passed, N failed".

SHELL        := /bin/bash
.DEFAULT_GOAL := help
.DELETE_ON_ERROR:

BUILD        ?= build
OUT          ?= out
VENV         ?= .venv
PYTHON       ?= python3
PY           := $(VENV)/bin/python
VENV_STAMP   := $(VENV)/.owmr-stamp
UNITY_DIR    ?= $(BUILD)/unity
UNITY_STAMP  := $(BUILD)/unity/.owmr-stamp
TEST_LOGS    := $(BUILD)/test-logs

HOST_CC      ?= cc
HOST_WARN    := -Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion
HOST_SAN     := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
HOST_CFLAGS  ?= -std=c11 -O1 -g $(HOST_WARN) $(HOST_SAN)

SUITES       :=
# A suite's pytest run writes its JUnit report: $(call PYTEST_REPORT,NAME) names
# it, and tests/suites.toml lists NAME among the suite's reports.
PYTEST_REPORT = --junitxml=$(TEST_LOGS)/$(1).xml -o junit_family=xunit2
HOST_TOOLS   :=

.PHONY: help setup setup-apt setup-venv setup-unity setup-tools test clean distclean

help:
	@echo "owmr targets:"
	@echo "  make setup          install everything (apt as root, .venv, Unity)"
	@echo "  make test           build and run every test suite (make lint among them)"
	@echo "  make lint           clang-format check and cppcheck over the C sources"
	@echo "  make test-under-load  the bus suites beside one busy loop per core"
	@echo "  make format         format the C sources with .clang-format"
	@echo "  make demo           the paper's point-to-point task over CAN, BLS vs PID"
	@echo "                      (FIRMWARE=pil: the board image on an emulated STM32F405)"
	@echo "  make reproduce      the paper's section 5 into out/reproduce/report.md (about 25 min)"
	@echo "  make firmware       cross-compile build/target/owmr-fw.elf and owmr-fw-slcan.elf"
	@echo "  make flash          write the firmware into a board through OpenOCD (make setup-flash first)"
	@echo "  make test-target    the core's Unity suite on an emulated Cortex-M4"
	@echo "  make bench-firmware flash/RAM and instructions per control step"
	@echo "  make bench-vcan     CAN runner start-up and AF_CAN throughput"
	@echo "  make bench-loop     closed-loop speed, latency and bus load"
	@echo "  make bench-send     one-shot owmr send against python -c 'import can'"
	@echo "  make bench-pil      lockstep speed of the firmware on an emulated MCU against owmr-fw"
	@echo "  make bench-world    lockstep speed and bus load of fleets of 1 to 16 robots"
	@echo "  make bench-sil      the SIL run's speed on the p2p task, beside the bus's"
	@echo "  make bench-planner  A* against peers, the paper's Table 2"
	@echo "  make bench-hybrid   hybrid replanning time against full-resolution A*"
	@echo "  make fuzz           libFuzzer harnesses, FUZZ_SECONDS each (node, E2E, codec, map, scenario)"
	@echo "  make mutate         mutation score of the firmware C (MUTATE_BUDGET=s, MUTATE_FILES=...)"
	@echo "  make soak           randomised fault campaigns over the p2p task through the fault gateway"
	@echo "  make clean          remove build/ and out/"

# ---- setup ---------------------------------------------------------------
# setup ends with every host program built, so each `owmr` subcommand works
# straight after it; the fragments add theirs to HOST_TOOLS.
setup: setup-apt setup-venv setup-unity setup-tools

setup-apt:
	@tools/setup_apt.sh

setup-venv: $(VENV_STAMP)

$(VENV_STAMP): requirements.txt tools/pyproject.toml
	@echo "setup: creating $(VENV) from requirements.txt"
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	@$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e tools/
	@touch $@

setup-unity: $(if $(filter $(BUILD)/unity,$(UNITY_DIR)),$(UNITY_STAMP),)
	@test -f $(UNITY_DIR)/src/unity.c || { echo "error: UNITY_DIR=$(UNITY_DIR) has no src/unity.c" >&2; exit 1; }

$(UNITY_STAMP): tools/unity.lock tools/fetch_unity.sh | $(VENV_STAMP)
	@tools/fetch_unity.sh $(PY) $(BUILD)/unity

# ---- layers ----------------------------------------------------------------
# In dependency order: a fragment may use the variables of those before it.
LAYERS := can_protocol/can_protocol.mk \
          host_runtime/host_runtime.mk \
          firmware/firmware.mk firmware/fx_bounds.mk firmware/target.mk firmware/posix.mk \
          host_sim/lcm.mk host_sim/planner.mk host_sim/fahp.mk host_sim/world.mk host_sim/sil.mk \
          host_sim/gateway/gateway.mk \
          tools/tools.mk tools/vcan.mk tools/mutate.mk \
          tests/fuzz/fuzz.mk
include $(LAYERS)
# Writing the image into a board (after target.mk, whose image it writes).
include firmware/flash.mk

setup-tools: $(HOST_TOOLS)

# ---- tests -----------------------------------------------------------------
test: setup
	@$(PY) tests/run_suites.py --logs $(TEST_LOGS) --all $(SUITES)

# The suites `make test` runs, and any variable's value (`make print-SUITES`).
.PHONY: list-suites
list-suites:
	@echo $(SUITES)
print-%:
	@echo $($*)

clean:
	rm -rf $(BUILD) $(OUT)

distclean: clean
	rm -rf $(VENV)

# ---- pytest, outside any CAN bus ---------------------------------------------
# Layers add what these tests need to PYTEST_DEPS; tests that need a CAN bus
# are marked `bus` and run in the suites that start one.
SUITES += pytest
.PHONY: suite-pytest
suite-pytest: $(PYTEST_DEPS) | setup-venv
	@$(PY) -m pytest -q -m "not bus and not lint" $(call PYTEST_REPORT,pytest) $(PYTEST_ARGS)

# ---- lint: formatting and static analysis of every C source -------------------
# One list for `make format` and `make lint`; the generated headers must exist
# for cppcheck to see the protocol's names.
LINT_DIRS      := firmware can_protocol host_runtime host_sim
LINT_FILES      = $(shell git ls-files --cached --others --exclude-standard -- $(foreach d,$(LINT_DIRS),'$(d)/*.c' '$(d)/*.h'))
LINT_CPPCHECK  := -I$(FW_CORE_INC) $(CAN_CFLAGS) -I$(FW_NODE_DIR) -I$(PLANNER_INC) -Ihost_runtime -Ihost_sim/world/robot -Ihost_sim/world/bus -Ihost_sim/world/sim -Ihost_sim/sil -I$(WORLD_INC) \
                  -I$(FW_PORT_DIR)
.PHONY: lint format suite-lint
SUITES += lint
lint: suite-lint
suite-lint: $(CAN_PROTO_H) $(CAN_GEN_H) | setup-venv
	@OWMR_LINT_FILES="$(LINT_FILES)" OWMR_CPPCHECK_FLAGS="$(LINT_CPPCHECK)" \
	  $(PY) -m pytest -q -m lint tests/lint $(call PYTEST_REPORT,lint) $(PYTEST_ARGS)

format:
	clang-format -i $(LINT_FILES)
