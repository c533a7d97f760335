# `make mutate`: the mutation score of the firmware C against the host unit
# suites (docs/mutation.md). Not part of `make test`: it builds and runs
# thousands of mutants. The tool is pinned in requirements-mutate.txt.
#
#   make mutate                          every area, within MUTATE_BUDGET seconds
#   make mutate MUTATE_FILES=firmware/core/src/pid.c   one source
#   make mutate MUTATE_BUDGET=600 MUTATE_SEED=7        a shorter seeded sample
#   make mutate MUTATE_RERUN=1           only the last run's survivors again
#
# Each area is NAME;MUTATED;TEST MAINS;HARNESS;LINKED SOURCES;CFLAGS;LIBS, the
# same sources and flags as the suites' own rules (firmware.mk, posix.mk,
# can_protocol.mk); the mutant takes its original's place in the link.

MUTATE_BUDGET ?= 1800
MUTATE_SEED   ?= 1
MUTATE_JOBS   ?= 2
MUTATE_FILES  ?=
MUTATE_RERUN  ?=
MUTATE_BUILD  ?= $(BUILD)/mutate
MUTATE_OUT    ?= $(OUT)/mutate
MUTATE_EQUIV  := tests/mutate/equivalent.toml
MUTATE_STAMP  := $(VENV)/.owmr-mutate-stamp

MUTATE_AREAS := \
  --area "core;$(FW_CORE_SRC);$(FW_CORE_TESTS);$(UNITY_SRC);$(FW_CORE_SRC) $(CAN_E2E_SRC);-I$(FW_CORE_INC) -I$(CAN_INC) -Itests/firmware/core $(UNITY_CFLAGS);-lm" \
  --area "node;$(FW_NODE_SRC);tests/firmware/node/test_node.c;$(UNITY_SRC);$(FW_NODE_LINK);$(FW_NODE_CFLAGS) $(UNITY_CFLAGS);-lm" \
  --area "e2e;$(CAN_E2E_SRC);$(CAN_TESTS:$(CAN_TEST_DIR)/%=tests/can_protocol/%.c);$(UNITY_SRC);$(CAN_GEN_C) $(CAN_E2E_SRC);-Ifirmware/core/include $(CAN_CFLAGS) $(UNITY_CFLAGS);"

.PHONY: mutate
$(MUTATE_STAMP): requirements-mutate.txt | setup-venv
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --require-hashes -r requirements-mutate.txt
	@touch $@

mutate: $(MUTATE_STAMP) $(CAN_C_DEPS) $(CAN_VECTORS_H) | setup-unity
	@nice -n 19 $(PY) tools/mutate.py $(MUTATE_AREAS) --cc "$(HOST_CC)" --cflags "$(HOST_CFLAGS)" \
	  --build $(MUTATE_BUILD) --out $(MUTATE_OUT) --equivalent $(MUTATE_EQUIV) \
	  --budget $(MUTATE_BUDGET) --seed $(MUTATE_SEED) --jobs $(MUTATE_JOBS) --files "$(MUTATE_FILES)" \
	  $(if $(MUTATE_RERUN),--rerun-survivors)
