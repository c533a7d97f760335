# host_sim/world: the world simulator's core (the true world: static map,
# robots as discs, the obstacle timeline, the simulated LiDAR, collisions and
# clearance; no transport, no I/O) and the standalone kinematic run of
# owmr-hybrid. Included by the top Makefile after the planner's fragments,
# whose variables it uses (the grid and status codes of the search core; the
# kinematic run drives a planner instance of the local job).
#
#   core       host_sim/world/core/*.c -> libowmr_world.a (headers
#              host_sim/world/include/owmr_world/{world,scan,collision}.h)
#   kinematic  host_sim/world/kinematic/*.c -> libowmr_world_run.a
#              (owmr_world/kinematic_run.h)
#
# Two builds like the planner's: release (-O2) and asan (HOST_CFLAGS, for the
# Unity tests and the sanitized tools).

WORLD_DIR      := host_sim/world
WORLD_INC      := $(WORLD_DIR)/include
WORLD_HDR      := $(wildcard $(WORLD_INC)/owmr_world/*.h $(WORLD_DIR)/*/*.h) $(PLANNER_HDR)
WORLD_BUILD    := $(PLANNER_BUILD)/world
WORLD_OBJDIR   := $(WORLD_BUILD)/obj
WORLD_SANDIR   := $(WORLD_BUILD)/asan
WORLD_SRC       = $(sort $(wildcard $(WORLD_DIR)/$(1)/*.c))
WORLD_OBJ       = $(patsubst $(WORLD_DIR)/%.c,$(WORLD_OBJDIR)/%.o,$(call WORLD_SRC,$(1)))
WORLD_SANOBJ    = $(patsubst $(WORLD_DIR)/%.c,$(WORLD_SANDIR)/%.o,$(call WORLD_SRC,$(1)))
WORLD_A        := $(WORLD_BUILD)/libowmr_world.a
WORLD_RUN_A    := $(WORLD_BUILD)/libowmr_world_run.a
WORLD_SAN_A    := $(WORLD_SANDIR)/libowmr_world.a
WORLD_SAN_RUN_A := $(WORLD_SANDIR)/libowmr_world_run.a
WORLD_TESTS    := $(sort $(wildcard tests/host_sim/world/test_*.c))
WORLD_TBINS    := $(patsubst tests/host_sim/world/%.c,$(WORLD_SANDIR)/tests/%,$(WORLD_TESTS))

.PHONY: world suite-world
world: $(WORLD_A) $(WORLD_RUN_A)

$(WORLD_OBJDIR)/%.o: $(WORLD_DIR)/%.c $(WORLD_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_RFLAGS) -c -o $@ $<

$(WORLD_SANDIR)/%.o: $(WORLD_DIR)/%.c $(WORLD_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_SFLAGS) -c -o $@ $<

$(WORLD_A): $(call WORLD_OBJ,core)
$(WORLD_RUN_A): $(call WORLD_OBJ,kinematic)
$(WORLD_SAN_A): $(call WORLD_SANOBJ,core)
$(WORLD_SAN_RUN_A): $(call WORLD_SANOBJ,kinematic)
$(WORLD_A) $(WORLD_RUN_A) $(WORLD_SAN_A) $(WORLD_SAN_RUN_A):
	@rm -f $@
	ar rcs $@ $^

# The planner's tools that run or scan the world (planner.mk, fahp.mk) link
# these; their link lines name them through PLANNER_TOOL_LINK.
$(PLANNER_TOOL) $(FAHP_TOOLS): $(WORLD_A) $(WORLD_RUN_A)
$(PLANNER_SANTOOL) $(FAHP_SANTOOLS): $(WORLD_SAN_A) $(WORLD_SAN_RUN_A)

# ---- tests -------------------------------------------------------------------
# Unity tests (tests/host_sim/world/test_*.c), ASan + UBSan, against the core,
# the kinematic run and the planner's libraries beneath it.
SUITES += world

$(WORLD_SANDIR)/tests/%: tests/host_sim/world/%.c $(WORLD_SAN_A) $(WORLD_SAN_RUN_A) \
                         $(PLANNER_SAN_CORE_A) $(WORLD_HDR) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_SFLAGS) $(UNITY_CFLAGS) -o $@ $< $(UNITY_SRC) $(WORLD_SAN_RUN_A) \
	  $(PLANNER_SAN_INPUT_A) $(PLANNER_SAN_LOCAL_A) $(WORLD_SAN_A) $(PLANNER_SAN_SEARCH_A) \
	  $(PLANNER_LIBS)

suite-world: $(WORLD_TBINS)
	@fail=0; for t in $(WORLD_TBINS); do echo "--- $$t"; $$t || fail=1; done; exit $$fail

# ---- the world process: the fleet on CAN buses (build/host_sim/owmr-world) ----
#   robot/  one robot's plant: motor channels, kinematics, localisation, its noise
#   bus/    the world's side of the protocol per robot, and the fleet on its buses
#   sim/    the process: CLI, lockstep and real-time loops, the surroundings
#           (map, obstacles, scans, collisions: the core above), LCM
# Links the C codec generated from the DBC (can_protocol.mk), the protocol's
# E2E library, the host runtime (host_runtime.mk), the LCM types (lcm.mk),
# the scenario and map input (planner.mk) and the world core.
ROBOT_DIR      := $(WORLD_DIR)/robot
WBUS_DIR       := $(WORLD_DIR)/bus
WSIM_DIR       := $(WORLD_DIR)/sim
WORLD_BIN      := $(PLANNER_BUILD)/owmr-world
ROBOT_SRC      := $(ROBOT_DIR)/plant.c $(ROBOT_DIR)/rng.c
ROBOT_HDR      := $(ROBOT_DIR)/plant.h $(ROBOT_DIR)/rng.h
WBUS_SRC       := $(WBUS_DIR)/proto.c $(WBUS_DIR)/fleet.c
WBUS_HDR       := $(WBUS_DIR)/proto.h $(WBUS_DIR)/fleet.h
WSIM_SRC       := $(WSIM_DIR)/surroundings.c $(WSIM_DIR)/world_step.c $(WSIM_DIR)/plant_opts.c \
                  $(WSIM_DIR)/main.c
WSIM_HDR       := $(WSIM_DIR)/surroundings.h $(WSIM_DIR)/world_step.h $(WSIM_DIR)/plant_opts.h
WORLD_PROC_INC := -I$(ROBOT_DIR) -I$(WBUS_DIR) -I$(WSIM_DIR) -I$(FW_CORE_INC) $(CAN_CFLAGS)
WORLD_DEFS     := -D_GNU_SOURCE
# The program's flags: HOST_CFLAGS (sanitizers on) unless overridden, e.g.
# `make world WORLD_CFLAGS="-std=c11 -O2 $(HOST_WARN)"` for a faster binary.
WORLD_CFLAGS   ?= $(HOST_CFLAGS)

$(WORLD_BIN): $(ROBOT_SRC) $(ROBOT_HDR) $(WBUS_SRC) $(WBUS_HDR) $(WSIM_SRC) $(WSIM_HDR) \
              $(HOSTRT_SRC) $(HOSTRT_HDR) $(HOSTRT_LAYOUT_H) $(CAN_C_DEPS) $(LCM_OBJ) \
              $(WORLD_SAN_A) $(PLANNER_SAN_INPUT_A) $(PLANNER_SAN_LOCAL_A) $(PLANNER_SAN_SEARCH_A)
	@mkdir -p $(@D)
	$(HOST_CC) $(WORLD_CFLAGS) $(WORLD_DEFS) $(WORLD_PROC_INC) -I$(PLANNER_INC) -I$(WORLD_INC) \
	  $(HOSTRT_CFLAGS) $(LCM_INC) -o $@ $(ROBOT_SRC) $(WBUS_SRC) $(WSIM_SRC) $(HOSTRT_SRC) \
	  $(CAN_E2E_SRC) $(CAN_GEN_C) $(LCM_OBJ) $(PLANNER_SAN_INPUT_A) $(PLANNER_SAN_LOCAL_A) \
	  $(WORLD_SAN_A) $(PLANNER_SAN_SEARCH_A) $(LCM_LIB) $(PLANNER_LIBS)

world: $(WORLD_BIN)
HOST_TOOLS += $(WORLD_BIN)
PYTEST_DEPS += $(WORLD_BIN)

# The same program at -O2 without sanitizers, on the release archives: the
# headline bus runs of `make reproduce` run it (owmr.paths, OWMR_BINARIES=release),
# and give the sanitized build's log bytes faster.
WORLD_REL_BIN  := $(PLANNER_BUILD)/owmr-world-release

$(WORLD_REL_BIN): $(ROBOT_SRC) $(ROBOT_HDR) $(WBUS_SRC) $(WBUS_HDR) $(WSIM_SRC) $(WSIM_HDR) \
                  $(HOSTRT_SRC) $(HOSTRT_HDR) $(HOSTRT_LAYOUT_H) $(CAN_C_DEPS) $(LCM_REL_OBJ) \
                  $(WORLD_A) $(PLANNER_INPUT_A) $(PLANNER_LOCAL_A) $(PLANNER_SEARCH_A)
	@mkdir -p $(@D)
	$(HOST_CC) -std=c11 -O2 -g $(HOST_WARN) $(WORLD_DEFS) $(WORLD_PROC_INC) -I$(PLANNER_INC) -I$(WORLD_INC) \
	  $(HOSTRT_CFLAGS) $(LCM_INC) -o $@ $(ROBOT_SRC) $(WBUS_SRC) $(WSIM_SRC) $(HOSTRT_SRC) \
	  $(CAN_E2E_SRC) $(CAN_GEN_C) $(LCM_REL_OBJ) $(PLANNER_INPUT_A) $(PLANNER_LOCAL_A) \
	  $(WORLD_A) $(PLANNER_SEARCH_A) $(LCM_LIB) $(PLANNER_LIBS)

# ---- one robot's plant as shared libraries, for the numpy and vector checks ---
# The model with the test-only layout table of its structures (plant_layout());
# the protocol side alone (proto_layout()).
PLANT_LIB       := $(PLANNER_BUILD)/libowmr_plant.so
PLANT_PROTO_LIB := $(PLANNER_BUILD)/libowmr_plant_proto.so
PLANT_LAYOUT    := tests/host_sim/plant/plant_layout.c
PYTEST_DEPS += $(PLANT_LIB) $(PLANT_PROTO_LIB)
$(PLANT_LIB): $(ROBOT_SRC) $(ROBOT_HDR) $(PLANT_LAYOUT) $(HOSTRT_LAYOUT_H)
	@mkdir -p $(@D)
	$(HOST_CC) -std=c11 -O2 -g $(HOST_WARN) $(WORLD_DEFS) -fPIC -shared \
	  -I$(ROBOT_DIR) $(HOSTRT_CFLAGS) -o $@ $(ROBOT_SRC) $(PLANT_LAYOUT) -lm
$(PLANT_PROTO_LIB): $(ROBOT_SRC) $(ROBOT_HDR) $(WBUS_DIR)/proto.c $(WBUS_DIR)/proto.h $(CAN_C_DEPS) \
                    $(HOSTRT_LAYOUT_H)
	@mkdir -p $(@D)
	$(HOST_CC) -std=c11 -O2 -g $(HOST_WARN) $(WORLD_DEFS) -fPIC -shared $(WORLD_PROC_INC) \
	  $(HOSTRT_CFLAGS) -o $@ $(ROBOT_SRC) $(WBUS_DIR)/proto.c $(CAN_E2E_SRC) $(CAN_GEN_C) -lm

# ---- the plant's Unity tests: one robot's model, its frames, the fleet -------
PLANT_TESTS     := $(sort $(wildcard tests/host_sim/plant/test_*.c))
PLANT_TEST_BINS := $(patsubst tests/host_sim/plant/%.c,$(PLANNER_BUILD)/tests/%,$(PLANT_TESTS))
$(PLANNER_BUILD)/tests/%: tests/host_sim/plant/%.c $(ROBOT_SRC) $(ROBOT_HDR) $(WBUS_SRC) $(WBUS_HDR) \
                          $(CAN_C_DEPS) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(WORLD_DEFS) $(WORLD_PROC_INC) $(HOSTRT_CFLAGS) $(UNITY_CFLAGS) \
	  -o $@ $< $(ROBOT_SRC) $(WBUS_SRC) $(CAN_E2E_SRC) $(CAN_GEN_C) $(UNITY_SRC) -lm

.PHONY: suite-plant world
SUITES += plant
suite-plant: $(PLANT_TEST_BINS)
	@fail=0; for t in $(PLANT_TEST_BINS); do echo "--- $$t"; $$t || fail=1; done; exit $$fail

# ---- the world on a virtual CAN bus, against a scripted SYNC peer --------------
.PHONY: suite-plant-bus
SUITES += plant-bus
suite-plant-bus: $(WORLD_BIN) $(LCM_PY_STAMP) | setup-venv
	@$(VENV)/bin/owmr vcan --timeout 600 -- $(PY) -m pytest -q -m bus tests/host_sim/plant $(call PYTEST_REPORT,plant-bus) $(PYTEST_ARGS)
