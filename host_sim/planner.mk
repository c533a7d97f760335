# host_sim/planner: the planner, one library per job, the owmr-plan tool, the
# maps, tests and the benchmark. Included by the top Makefile.
#
#   search   grid, status codes, workspace, heap, path, A*, JPS, downscaling
#            (host_sim/planner/search/, headers include/owmr_search/)
#   local    AHP, FAHP, candidates, objectives and the planner instance: known
#            map, moves, reference path, hybrid, FAHP alone, A* follower
#            (local/, include/owmr_local/); uses search
#   input    map files and the scenario YAML (input/, include/owmr_input/);
#            uses local and search, and the world's obstacle type
#            (host_sim/world/include/owmr_world/world.h)
#   methods  the table of methods owmr-plan dispatches on (methods/,
#            include/owmr_methods/); fahp and hybrid run the world's
#            kinematic run (host_sim/world.mk)
#
# Each library has two builds:
#   release  -O2, no sanitizers: $(PLANNER_BUILD)/planner/libowmr_<job>.a, and the
#            search, local and input objects together in libowmr_planner.so
#            (loaded by the Python bindings, the tests and the benchmark);
#   asan     HOST_CFLAGS (ASan + UBSan): the Unity tests and a sanitized
#            owmr-plan that the pytest bad-input tests run.
#
# owmr-plan links the world libraries too: their variables are defined by
# host_sim/world.mk, included after this fragment, so the link lines use them
# through recursively expanded variables and world.mk adds them to the
# prerequisites.

PLANNER_DIR     := host_sim/planner
PLANNER_INC     := $(PLANNER_DIR)/include
PLANNER_WORLD_H := $(wildcard host_sim/world/include/owmr_world/*.h)
PLANNER_HDR     := $(wildcard $(PLANNER_INC)/owmr_*/*.h $(PLANNER_DIR)/*/*.h) $(PLANNER_WORLD_H) \
                   $(HOSTRT_LAYOUT_H)
PLANNER_BUILD   := $(BUILD)/host_sim
PLANNER_OBJDIR  := $(PLANNER_BUILD)/planner/obj
PLANNER_SANDIR  := $(PLANNER_BUILD)/planner/asan
PLANNER_SRC      = $(sort $(wildcard $(PLANNER_DIR)/$(1)/*.c))
PLANNER_OBJ      = $(patsubst $(PLANNER_DIR)/%.c,$(PLANNER_OBJDIR)/%.o,$(call PLANNER_SRC,$(1)))
PLANNER_SANOBJ   = $(patsubst $(PLANNER_DIR)/%.c,$(PLANNER_SANDIR)/%.o,$(call PLANNER_SRC,$(1)))
PLANNER_SEARCH_A     := $(PLANNER_BUILD)/planner/libowmr_search.a
PLANNER_LOCAL_A      := $(PLANNER_BUILD)/planner/libowmr_local.a
PLANNER_INPUT_A      := $(PLANNER_BUILD)/planner/libowmr_input.a
PLANNER_METHODS_A    := $(PLANNER_BUILD)/planner/libowmr_methods.a
PLANNER_SAN_SEARCH_A := $(PLANNER_SANDIR)/libowmr_search.a
PLANNER_SAN_LOCAL_A  := $(PLANNER_SANDIR)/libowmr_local.a
PLANNER_SAN_INPUT_A  := $(PLANNER_SANDIR)/libowmr_input.a
PLANNER_SAN_METHODS_A := $(PLANNER_SANDIR)/libowmr_methods.a
# The three libraries below the methods, in link order.
PLANNER_CORE_A     := $(PLANNER_INPUT_A) $(PLANNER_LOCAL_A) $(PLANNER_SEARCH_A)
PLANNER_SAN_CORE_A := $(PLANNER_SAN_INPUT_A) $(PLANNER_SAN_LOCAL_A) $(PLANNER_SAN_SEARCH_A)
# What the planner's tools link of the planner (the world's part: world.mk).
PLANNER_TOOL_DEPS     := $(PLANNER_METHODS_A) $(PLANNER_CORE_A)
PLANNER_SAN_TOOL_DEPS := $(PLANNER_SAN_METHODS_A) $(PLANNER_SAN_CORE_A)
PLANNER_SO      := $(PLANNER_BUILD)/libowmr_planner.so
PLANNER_TOOL    := $(PLANNER_BUILD)/owmr-plan
PLANNER_SANTOOL := $(PLANNER_SANDIR)/owmr-plan
PLANNER_LIBS    := -lpng -lyaml -lm
# WORLD_INC comes from host_sim/world.mk (recipes expand these late).
PLANNER_RFLAGS   = -std=c11 -O2 -g $(HOST_WARN) -fPIC -I$(PLANNER_INC) -I$(WORLD_INC) $(HOSTRT_CFLAGS)
PLANNER_SFLAGS   = $(HOST_CFLAGS) -I$(PLANNER_INC) -I$(WORLD_INC) $(HOSTRT_CFLAGS)
# Everything owmr-plan links, in link order (the world's libraries: world.mk).
PLANNER_TOOL_LINK     = $(PLANNER_METHODS_A) $(WORLD_RUN_A) $(PLANNER_INPUT_A) $(PLANNER_LOCAL_A) \
                        $(WORLD_A) $(PLANNER_SEARCH_A) $(PLANNER_LIBS)
PLANNER_SAN_TOOL_LINK = $(PLANNER_SAN_METHODS_A) $(WORLD_SAN_RUN_A) $(PLANNER_SAN_INPUT_A) \
                        $(PLANNER_SAN_LOCAL_A) $(WORLD_SAN_A) $(PLANNER_SAN_SEARCH_A) $(PLANNER_LIBS)
PLANNER_TESTS   := $(sort $(wildcard tests/host_sim/planner/test_*.c))
PLANNER_TBINS   := $(patsubst tests/host_sim/planner/%.c,$(PLANNER_SANDIR)/tests/%,$(PLANNER_TESTS))
PLANNER_MAPS    := host_sim/maps
PLANNER_BIGMAPS := $(PLANNER_BUILD)/maps/warehouse_1600x1200.yaml \
                   $(PLANNER_BUILD)/maps/warehouse_4000x3000.yaml

.PHONY: planner planner-maps suite-planner bench-planner

planner: $(PLANNER_TOOL) $(PLANNER_TOOL_DEPS) $(PLANNER_SO)
HOST_TOOLS += $(PLANNER_TOOL) $(PLANNER_SO)

$(PLANNER_OBJDIR)/%.o: $(PLANNER_DIR)/%.c $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_RFLAGS) -c -o $@ $<

$(PLANNER_SANDIR)/%.o: $(PLANNER_DIR)/%.c $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_SFLAGS) -c -o $@ $<

# One archive per job, release and asan.
$(PLANNER_SEARCH_A): $(call PLANNER_OBJ,search)
$(PLANNER_LOCAL_A): $(call PLANNER_OBJ,local)
$(PLANNER_INPUT_A): $(call PLANNER_OBJ,input)
$(PLANNER_METHODS_A): $(call PLANNER_OBJ,methods)
$(PLANNER_SAN_SEARCH_A): $(call PLANNER_SANOBJ,search)
$(PLANNER_SAN_LOCAL_A): $(call PLANNER_SANOBJ,local)
$(PLANNER_SAN_INPUT_A): $(call PLANNER_SANOBJ,input)
$(PLANNER_SAN_METHODS_A): $(call PLANNER_SANOBJ,methods)
$(PLANNER_CORE_A) $(PLANNER_METHODS_A) $(PLANNER_SAN_CORE_A) $(PLANNER_SAN_METHODS_A):
	@rm -f $@
	ar rcs $@ $^

# The ctypes bindings load one object with the search, local and input jobs.
$(PLANNER_SO): $(call PLANNER_OBJ,search) $(call PLANNER_OBJ,local) $(call PLANNER_OBJ,input)
	$(HOST_CC) -shared -o $@ $^ $(PLANNER_LIBS)

$(PLANNER_TOOL): $(PLANNER_DIR)/tools/owmr_plan.c $(PLANNER_TOOL_DEPS) $(PLANNER_HDR)
	$(HOST_CC) $(PLANNER_RFLAGS) -o $@ $< $(PLANNER_TOOL_LINK)

$(PLANNER_SANTOOL): $(PLANNER_DIR)/tools/owmr_plan.c $(PLANNER_SAN_TOOL_DEPS) $(PLANNER_HDR)
	$(HOST_CC) $(PLANNER_SFLAGS) -o $@ $< $(PLANNER_SAN_TOOL_LINK)

# ---- maps: the committed 800x600 warehouses, the big ones generated ---------
$(PLANNER_BIGMAPS) &: $(PLANNER_MAPS)/make_maps.py | setup-venv
	$(PY) $(PLANNER_MAPS)/make_maps.py --big $(PLANNER_BUILD)/maps

# The committed paper warehouse is what its generator makes (--check writes nothing).
planner-maps: $(PLANNER_BIGMAPS)
	$(PY) $(PLANNER_MAPS)/make_paper_warehouse.py --check

# ---- tests -------------------------------------------------------------------
# Unity tests (tests/host_sim/planner/test_*.c, each with its own main) run
# under ASan/UBSan against the search, local and input jobs; the pytest tests
# in the same folder run in suite-pytest.
SUITES += planner
PYTEST_DEPS += $(PLANNER_TOOL) $(PLANNER_SANTOOL) $(PLANNER_SO)

$(PLANNER_SANDIR)/tests/%: tests/host_sim/planner/%.c $(PLANNER_SAN_CORE_A) $(PLANNER_HDR) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_SFLAGS) $(UNITY_CFLAGS) -Itests/host_sim/planner -o $@ $< \
	  $(UNITY_SRC) $(PLANNER_SAN_CORE_A) $(PLANNER_LIBS)

suite-planner: $(PLANNER_TBINS) $(PLANNER_TOOL) $(PLANNER_SANTOOL) $(PLANNER_SO)
	@fail=0; for t in $(PLANNER_TBINS); do echo "--- $$t"; $$t || fail=1; done; exit $$fail

# ---- benchmark: our A* and JPS against the PyPI peers, the paper's Table 2 ----
PLANNER_BENCH_STAMP := $(VENV)/.owmr-bench-stamp

$(PLANNER_BENCH_STAMP): requirements-bench.txt | setup-venv
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-bench.txt
	@touch $@

# The hybrid's replanning times (host_sim/fahp.mk) close the report.
bench-planner: $(PLANNER_BENCH_STAMP) $(PLANNER_SO) $(PLANNER_TOOL) $(PLANNER_BIGMAPS)
	$(PY) $(PLANNER_DIR)/bench/bench_planner.py --lib $(PLANNER_SO) \
	  --maps $(PLANNER_MAPS)/warehouse.yaml $(PLANNER_BIGMAPS)
	@$(MAKE) --no-print-directory bench-hybrid
