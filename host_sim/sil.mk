# host_sim/sil: one robot's lockstep run in one process, software in the loop
# (docs/sil.md): the world's step, the firmware node with the control core and
# the scripted commander on an in-memory CAN bus. Included by the top Makefile
# after world.mk, whose sources and variables it uses.
#
#   build/host_sim/owmr-sil          ASan + UBSan (HOST_CFLAGS), like every host tool
#   build/host_sim/owmr-sil-release  -O2 without sanitizers: what `owmr run
#                                    --transport sil` and the sweeps run
#   make suite-sil                   Unity tests of the in-memory bus and the commander
#   make bench-sil                   the SIL's speed on the p2p task, beside the bus's

SIL_DIR        := host_sim/sil
SIL_BIN        := $(PLANNER_BUILD)/owmr-sil
SIL_REL_BIN    := $(PLANNER_BUILD)/owmr-sil-release
SIL_SRC        := $(SIL_DIR)/membus.c $(SIL_DIR)/commander.c $(SIL_DIR)/main.c
SIL_HDR        := $(SIL_DIR)/membus.h $(SIL_DIR)/commander.h
# The world's step without its process (sim/main.c), the node without its port.
SIL_WORLD_SRC  := $(ROBOT_SRC) $(WBUS_SRC) $(WSIM_DIR)/surroundings.c $(WSIM_DIR)/world_step.c \
                  $(WSIM_DIR)/plant_opts.c
SIL_LINK_SRC   := $(SIL_SRC) $(SIL_WORLD_SRC) $(FW_NODE_SRC) $(FW_CORE_SRC) $(CAN_E2E_SRC) \
                  $(CAN_GEN_C) $(HOSTRT_DIR)/cli.c $(HOSTRT_DIR)/clock.c
# Recursive: LCM_INC names the venv's LCM, which a fresh clone has only
# once setup has run.
SIL_INC         = -I$(SIL_DIR) $(WORLD_PROC_INC) -I$(FW_NODE_DIR) -I$(PLANNER_INC) -I$(WORLD_INC) \
                  $(HOSTRT_CFLAGS) $(LCM_INC)
SIL_DEPS       := $(SIL_SRC) $(SIL_HDR) $(SIL_WORLD_SRC) $(ROBOT_HDR) $(WBUS_HDR) $(WSIM_HDR) \
                  $(FW_NODE_LINK) $(FW_NODE_HDRS) $(CAN_C_DEPS) $(HOSTRT_HDR) $(LCM_OBJ)

.PHONY: sil suite-sil bench-sil
sil: $(SIL_BIN) $(SIL_REL_BIN)

$(SIL_BIN): $(SIL_DEPS) $(WORLD_SAN_A) $(PLANNER_SAN_INPUT_A) $(PLANNER_SAN_LOCAL_A) $(PLANNER_SAN_SEARCH_A)
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(WORLD_DEFS) $(SIL_INC) -o $@ $(SIL_LINK_SRC) $(LCM_OBJ) \
	  $(PLANNER_SAN_INPUT_A) $(PLANNER_SAN_LOCAL_A) $(WORLD_SAN_A) $(PLANNER_SAN_SEARCH_A) \
	  $(LCM_LIB) $(PLANNER_LIBS)

$(SIL_REL_BIN): $(SIL_DEPS) $(LCM_REL_OBJ) $(WORLD_A) $(PLANNER_INPUT_A) $(PLANNER_LOCAL_A) \
                $(PLANNER_SEARCH_A)
	@mkdir -p $(@D)
	$(HOST_CC) -std=c11 -O2 -g $(HOST_WARN) $(WORLD_DEFS) $(SIL_INC) -o $@ $(SIL_LINK_SRC) $(LCM_REL_OBJ) \
	  $(PLANNER_INPUT_A) $(PLANNER_LOCAL_A) $(WORLD_A) $(PLANNER_SEARCH_A) $(LCM_LIB) $(PLANNER_LIBS)

HOST_TOOLS += $(SIL_BIN) $(SIL_REL_BIN)
PYTEST_DEPS += $(SIL_BIN) $(SIL_REL_BIN)
# The loop suite compares the SIL's logs with the bus's.
suite-loop: $(SIL_REL_BIN)

# ---- Unity tests: the in-memory bus and the commander, ASan + UBSan ----------
SIL_TESTS      := $(sort $(wildcard tests/host_sim/sil/test_*.c))
SIL_TEST_BINS  := $(patsubst tests/host_sim/sil/%.c,$(PLANNER_BUILD)/tests/sil/%,$(SIL_TESTS))
SUITES += sil

$(PLANNER_BUILD)/tests/sil/%: tests/host_sim/sil/%.c $(SIL_DIR)/membus.c $(SIL_DIR)/commander.c \
                              $(SIL_HDR) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(WORLD_DEFS) -I$(SIL_DIR) $(UNITY_CFLAGS) -o $@ $< \
	  $(SIL_DIR)/membus.c $(SIL_DIR)/commander.c $(UNITY_SRC) -lm

suite-sil: $(SIL_TEST_BINS)
	@fail=0; for t in $(SIL_TEST_BINS); do echo "--- $$t"; $$t || fail=1; done; exit $$fail

# The SIL's speed on the p2p task (median of repeated runs), with the vcan
# lockstep run's beside it when a bus can be had (owmr vcan), else alone.
bench-sil: setup $(SIL_REL_BIN) $(FW_POSIX_BIN) $(WORLD_BIN)
	@$(PY) tools/bench_sil.py --out $(OUT)/bench-sil $(BENCH_SIL_ARGS)
