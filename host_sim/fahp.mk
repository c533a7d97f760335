# host_sim: the FAHP and A*-FAHP hybrid tools on top of the planner's libraries
# (host_sim/planner.mk, included before this fragment) and the world's
# (host_sim/world.mk, included after it: the kinematic run of owmr-hybrid;
# world.mk adds its libraries to these tools' prerequisites, the link lines
# name them through PLANNER_TOOL_LINK). owmr-planner links no world library.
#
#   owmr-fahp     FAHP weights, lambda_max, CI, CR for given a, b, c, d
#   owmr-hybrid   a scenario run: plans, replans, sub-goals, travel, clearance
#   owmr-planner  the planner as the commander node on a CAN bus
#   bench-hybrid  replanning times of the hybrid against full-resolution A*

FAHP_TOOLS    := $(PLANNER_BUILD)/owmr-fahp $(PLANNER_BUILD)/owmr-hybrid
FAHP_SANTOOLS := $(PLANNER_SANDIR)/owmr-fahp $(PLANNER_SANDIR)/owmr-hybrid

.PHONY: fahp bench-hybrid
fahp: $(FAHP_TOOLS)

$(PLANNER_BUILD)/owmr-%: $(PLANNER_DIR)/tools/owmr_%.c $(PLANNER_TOOL_DEPS) $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_RFLAGS) -o $@ $< $(PLANNER_TOOL_LINK)

$(PLANNER_SANDIR)/owmr-%: $(PLANNER_DIR)/tools/owmr_%.c $(PLANNER_SAN_TOOL_DEPS) $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_SFLAGS) -o $@ $< $(PLANNER_SAN_TOOL_LINK)

# The pytest suite runs the sanitized tools for bad input and the release
# ones for the scenario runs.
PYTEST_DEPS += $(FAHP_TOOLS) $(FAHP_SANTOOLS) $(FAHP_PLANNER_BIN)

# Replanning times on the shipped scenarios: the hybrid (downscaled A*)
# against the A* follower at full resolution, in the same run.
bench-hybrid: $(FAHP_TOOLS)
	$(PY) host_sim/planner/bench/bench_hybrid.py --tool $(PLANNER_BUILD)/owmr-hybrid \
	  host_sim/scenarios/warehouse_static.yaml host_sim/scenarios/warehouse_dynamic.yaml

# ---- owmr-planner: the planner as the commander node on a CAN bus -------------
# One module per job in host_sim/planner/tools/: the process (owmr_planner.c),
# scans to map-frame rays (scan_frame), the robot share frames (robot_share),
# scans and offers over LCM
# (lcm_link). Links the protocol (can_protocol.mk), the host runtime and the
# LCM types (lcm.mk), all included before this fragment, and the planner's
# input, local and search libraries; never the world's: the planner sees the
# world only through the scans on LCM (tests/host_sim/planner/test_planner_fleet.py
# checks the binary holds no LiDAR).
FAHP_PLANNER_BIN  := $(PLANNER_BUILD)/owmr-planner
FAHP_PLANNER_MODS := $(addprefix $(PLANNER_DIR)/tools/,scan_frame.c robot_share.c lcm_link.c)
FAHP_PLANNER_HDR  := $(wildcard $(PLANNER_DIR)/tools/*.h)
FAHP_PLANNER_SRC  := $(PLANNER_DIR)/tools/owmr_planner.c $(FAHP_PLANNER_MODS) $(HOSTRT_SRC)

$(FAHP_PLANNER_BIN): $(FAHP_PLANNER_SRC) $(FAHP_PLANNER_HDR) $(HOSTRT_HDR) $(CAN_C_DEPS) \
                     $(LCM_OBJ) $(PLANNER_SAN_CORE_A) $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_SFLAGS) -D_GNU_SOURCE $(HOSTRT_CFLAGS) -I$(FW_CORE_INC) $(CAN_CFLAGS) \
	  $(LCM_INC) -o $@ $(FAHP_PLANNER_SRC) $(CAN_E2E_SRC) $(CAN_GEN_C) $(LCM_OBJ) \
	  $(PLANNER_SAN_CORE_A) $(LCM_LIB) $(PLANNER_LIBS)

# The same at -O2 without sanitizers, for the headline bus runs of `make reproduce`.
FAHP_PLANNER_REL_BIN := $(PLANNER_BUILD)/owmr-planner-release

$(FAHP_PLANNER_REL_BIN): $(FAHP_PLANNER_SRC) $(FAHP_PLANNER_HDR) $(HOSTRT_HDR) $(CAN_C_DEPS) \
                         $(LCM_REL_OBJ) $(PLANNER_CORE_A) $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_RFLAGS) -D_GNU_SOURCE $(HOSTRT_CFLAGS) -I$(FW_CORE_INC) $(CAN_CFLAGS) \
	  $(LCM_INC) -o $@ $(FAHP_PLANNER_SRC) $(CAN_E2E_SRC) $(CAN_GEN_C) $(LCM_REL_OBJ) \
	  $(PLANNER_CORE_A) $(LCM_LIB) $(PLANNER_LIBS)

# The Unity tests of owmr-planner's modules (in the planner suite) link the
# module under test; the pattern rule of planner.mk links the libraries only.
FAHP_PLANNER_TESTS := $(addprefix $(PLANNER_SANDIR)/tests/,test_scan_frame test_robot_share \
                        test_lcm_link)
$(PLANNER_SANDIR)/tests/test_scan_frame: $(PLANNER_DIR)/tools/scan_frame.c
$(PLANNER_SANDIR)/tests/test_robot_share: $(PLANNER_DIR)/tools/robot_share.c $(CAN_C_DEPS)
$(PLANNER_SANDIR)/tests/test_lcm_link: $(PLANNER_DIR)/tools/lcm_link.c $(HOSTRT_DIR)/clock.c \
                                       $(LCM_OBJ)
$(FAHP_PLANNER_TESTS): $(PLANNER_SANDIR)/tests/%: tests/host_sim/planner/%.c $(FAHP_PLANNER_HDR) \
                       $(PLANNER_HDR) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_SFLAGS) $(UNITY_CFLAGS) -I$(PLANNER_DIR)/tools -I$(FW_CORE_INC) \
	  $(CAN_CFLAGS) $(LCM_INC) -o $@ $< $(filter %.c %.o %.a,$(filter-out $<,$^)) $(UNITY_SRC) \
	  $(LCM_LIB) $(PLANNER_LIBS)

fahp: $(FAHP_PLANNER_BIN)
HOST_TOOLS += $(FAHP_TOOLS) $(FAHP_PLANNER_BIN)

# The planner in the loop (firmware, plant and owmr-planner on a virtual CAN
# bus, through `owmr run`) is tests/loop/test_planner_loop.py, in the loop
# suite's guest (tools/tools.mk): the planner is one more thing it needs.
suite-loop: $(FAHP_PLANNER_BIN)
