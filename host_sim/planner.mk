# host_sim/planner: the grid-search planner library (maps, inflation, A*,
# jump point search, downscaling, and the FAHP / hybrid methods built on
# them), the owmr-plan tool, the maps, tests and the benchmark.
# Included by the top Makefile.
#
# Every host_sim/planner/src/*.c joins the library. Two builds of it:
#   release  -O2, no sanitizers: libowmr_planner.a (owmr-plan links it) and
#            libowmr_planner.so (loaded by the Python tests and the benchmark);
#   asan     HOST_CFLAGS (ASan + UBSan): the Unity tests and a sanitized
#            owmr-plan that the pytest bad-input tests run.

PLANNER_DIR     := host_sim/planner
PLANNER_INC     := $(PLANNER_DIR)/include
PLANNER_SRC     := $(sort $(wildcard $(PLANNER_DIR)/src/*.c))
PLANNER_HDR     := $(wildcard $(PLANNER_INC)/owmr_planner/*.h $(PLANNER_DIR)/src/*.h) $(HOSTRT_LAYOUT_H)
PLANNER_BUILD   := $(BUILD)/host_sim
PLANNER_OBJDIR  := $(PLANNER_BUILD)/planner/obj
PLANNER_SANDIR  := $(PLANNER_BUILD)/planner/asan
PLANNER_OBJ     := $(patsubst $(PLANNER_DIR)/src/%.c,$(PLANNER_OBJDIR)/%.o,$(PLANNER_SRC))
PLANNER_SANOBJ  := $(patsubst $(PLANNER_DIR)/src/%.c,$(PLANNER_SANDIR)/%.o,$(PLANNER_SRC))
PLANNER_A       := $(PLANNER_BUILD)/libowmr_planner.a
PLANNER_SO      := $(PLANNER_BUILD)/libowmr_planner.so
PLANNER_SAN_A   := $(PLANNER_SANDIR)/libowmr_planner.a
PLANNER_TOOL    := $(PLANNER_BUILD)/owmr-plan
PLANNER_SANTOOL := $(PLANNER_SANDIR)/owmr-plan
PLANNER_LIBS    := -lpng -lyaml -lm
PLANNER_RFLAGS  := -std=c11 -O2 -g $(HOST_WARN) -fPIC -I$(PLANNER_INC) $(HOSTRT_CFLAGS)
PLANNER_SFLAGS  := $(HOST_CFLAGS) -I$(PLANNER_INC) $(HOSTRT_CFLAGS)
PLANNER_TESTS   := $(sort $(wildcard tests/host_sim/planner/test_*.c))
PLANNER_TBINS   := $(patsubst tests/host_sim/planner/%.c,$(PLANNER_SANDIR)/tests/%,$(PLANNER_TESTS))
PLANNER_MAPS    := host_sim/maps
PLANNER_BIGMAPS := $(PLANNER_BUILD)/maps/warehouse_1600x1200.yaml \
                   $(PLANNER_BUILD)/maps/warehouse_4000x3000.yaml

.PHONY: planner planner-maps suite-planner bench-planner

planner: $(PLANNER_TOOL) $(PLANNER_A) $(PLANNER_SO)
HOST_TOOLS += $(PLANNER_TOOL) $(PLANNER_SO)

$(PLANNER_OBJDIR)/%.o: $(PLANNER_DIR)/src/%.c $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_RFLAGS) -c -o $@ $<

$(PLANNER_SANDIR)/%.o: $(PLANNER_DIR)/src/%.c $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_SFLAGS) -c -o $@ $<

$(PLANNER_A): $(PLANNER_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(PLANNER_SAN_A): $(PLANNER_SANOBJ)
	@rm -f $@
	ar rcs $@ $^

$(PLANNER_SO): $(PLANNER_OBJ)
	$(HOST_CC) -shared -o $@ $^ $(PLANNER_LIBS)

$(PLANNER_TOOL): $(PLANNER_DIR)/tools/owmr_plan.c $(PLANNER_A) $(PLANNER_HDR)
	$(HOST_CC) $(PLANNER_RFLAGS) -o $@ $< $(PLANNER_A) $(PLANNER_LIBS)

$(PLANNER_SANTOOL): $(PLANNER_DIR)/tools/owmr_plan.c $(PLANNER_SAN_A) $(PLANNER_HDR)
	$(HOST_CC) $(PLANNER_SFLAGS) -o $@ $< $(PLANNER_SAN_A) $(PLANNER_LIBS)

# ---- maps: the committed 800x600 warehouse, the big ones generated ----------
$(PLANNER_BIGMAPS) &: $(PLANNER_MAPS)/make_maps.py | setup-venv
	$(PY) $(PLANNER_MAPS)/make_maps.py --big $(PLANNER_BUILD)/maps

planner-maps: $(PLANNER_BIGMAPS)

# ---- tests -------------------------------------------------------------------
# Unity tests (tests/host_sim/planner/test_*.c, each with its own main) run
# under ASan/UBSan; the pytest tests in the same folder run in suite-pytest.
SUITES += planner
PYTEST_DEPS += $(PLANNER_TOOL) $(PLANNER_SANTOOL) $(PLANNER_SO)

$(PLANNER_SANDIR)/tests/%: tests/host_sim/planner/%.c $(PLANNER_SAN_A) $(PLANNER_HDR) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(PLANNER_SFLAGS) $(UNITY_CFLAGS) -Itests/host_sim/planner -o $@ $< \
	  $(UNITY_SRC) $(PLANNER_SAN_A) $(PLANNER_LIBS)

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
