# host_sim: the FAHP and A*-FAHP hybrid tools on top of the planner library
# (host_sim/planner.mk builds the library from every host_sim/planner/src/*.c,
# FAHP and hybrid sources included). Included by the top Makefile, before
# planner.mk, so the library paths are spelled out here.
#
#   owmr-fahp     FAHP weights, lambda_max, CI, CR for given a, b, c, d
#   owmr-hybrid   a scenario run: plans, replans, sub-goals, travel, clearance
#   bench-hybrid  replanning times of the hybrid against full-resolution A*

FAHP_BUILD    := $(BUILD)/host_sim
FAHP_SANDIR   := $(FAHP_BUILD)/planner/asan
FAHP_LIB_A    := $(FAHP_BUILD)/libowmr_planner.a
FAHP_SAN_A    := $(FAHP_SANDIR)/libowmr_planner.a
FAHP_INC      := host_sim/planner/include
FAHP_HDR      := $(wildcard $(FAHP_INC)/owmr_planner/*.h)
FAHP_LIBS     := -lpng -lyaml -lm
FAHP_TOOLS    := $(FAHP_BUILD)/owmr-fahp $(FAHP_BUILD)/owmr-hybrid
FAHP_SANTOOLS := $(FAHP_SANDIR)/owmr-fahp $(FAHP_SANDIR)/owmr-hybrid

.PHONY: fahp bench-hybrid
fahp: $(FAHP_TOOLS)

$(FAHP_BUILD)/owmr-%: host_sim/planner/tools/owmr_%.c $(FAHP_LIB_A) $(FAHP_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) -std=c11 -O2 -g $(HOST_WARN) -I$(FAHP_INC) -o $@ $< $(FAHP_LIB_A) $(FAHP_LIBS)

$(FAHP_SANDIR)/owmr-%: host_sim/planner/tools/owmr_%.c $(FAHP_SAN_A) $(FAHP_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -I$(FAHP_INC) -o $@ $< $(FAHP_SAN_A) $(FAHP_LIBS)

# The pytest suite runs the sanitized tools for bad input and the release
# ones for the scenario runs.
PYTEST_DEPS += $(FAHP_TOOLS) $(FAHP_SANTOOLS) $(FAHP_BUILD)/owmr-planner

# Replanning times on the shipped scenarios: the hybrid (downscaled A*)
# against the A* follower at full resolution, in the same run.
bench-hybrid: $(FAHP_TOOLS)
	$(PY) host_sim/planner/bench/bench_hybrid.py --tool $(FAHP_BUILD)/owmr-hybrid \
	  host_sim/scenarios/warehouse_static.yaml host_sim/scenarios/warehouse_dynamic.yaml

# ---- owmr-planner: the planner as the commander node on a CAN bus -------------
# Reuses the plant's SocketCAN port (host_sim/plant/can_io.c), the firmware
# core's E2E module, the C codec generated from the DBC and the LCM types, all
# built by their own fragments (included after this one, hence the paths).
FAHP_PLANNER_BIN := $(FAHP_BUILD)/owmr-planner
FAHP_PLANNER_DEP := host_sim/planner/tools/owmr_planner.c host_sim/plant/can_io.c host_sim/plant/can_io.h \
                    firmware/core/src/e2e.c $(BUILD)/gen/owmr.c $(BUILD)/host_sim/lcm_types.o \
                    $(FAHP_SAN_A) $(FAHP_HDR)

$(FAHP_PLANNER_BIN): $(FAHP_PLANNER_DEP)
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -D_GNU_SOURCE -I$(FAHP_INC) -Ihost_sim/plant -Ifirmware/core/include \
	  -I$(BUILD)/gen $(PLANT_LCM_INC) -o $@ host_sim/planner/tools/owmr_planner.c \
	  host_sim/plant/can_io.c firmware/core/src/e2e.c $(BUILD)/gen/owmr.c $(BUILD)/host_sim/lcm_types.o \
	  $(FAHP_SAN_A) $(PLANT_LCM_LIB) $(FAHP_LIBS)

fahp: $(FAHP_PLANNER_BIN)

# The planner in the loop (firmware, plant and owmr-planner on a virtual CAN
# bus, through `owmr run`) is tests/loop/test_planner_loop.py, in the loop
# suite's guest (tools/tools.mk): the planner is one more thing it needs.
suite-loop: $(FAHP_PLANNER_BIN)
