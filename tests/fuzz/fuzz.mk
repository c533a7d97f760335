# tests/fuzz: libFuzzer harnesses built with clang, ASan and UBSan, one per
# input surface (docs/testing.md, "Fuzzing"). Included by the top Makefile
# after every layer whose sources it links.
#
#   node_rx    firmware/node over sequences of frames and time steps
#   e2e        the E2E receiver (can_protocol/src/e2e.c)
#   codec      the codec generated from the DBC, through the round-trip
#              checks `cantools generate_c_source --generate-fuzzer` writes
#   map_load   map_server YAML and PGM/PNG images (host_sim/planner/input)
#   scenario   scenario YAML (host_sim/planner/input)
#
# `make fuzz` runs each harness for FUZZ_SECONDS after replaying its
# regressions (tests/fuzz/regressions/NAME/, every input that ever crashed
# it); suite-fuzz is the same run as a suite of `make test`, with a short
# default. The seeds are written by tests/fuzz/make_seeds.py from the DBC and
# the maps and scenarios in host_sim/; what the fuzzer adds to them is kept
# in build/fuzz/corpus/NAME/ from run to run.

FUZZ_CC        ?= clang
FUZZ_SECONDS   ?= 5
FUZZ_RSS_MB    ?= 2048
FUZZ_DIR       := $(BUILD)/fuzz
FUZZ_SRC_DIR   := tests/fuzz
FUZZ_NAMES     := node_rx e2e codec map_load scenario
FUZZ_BINS      := $(addprefix $(FUZZ_DIR)/fuzz_,$(FUZZ_NAMES))
FUZZ_SEEDS     := $(FUZZ_DIR)/seeds/.owmr-stamp
FUZZ_SAN       := -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
FUZZ_CFLAGS    := -std=c11 -O2 -g $(HOST_WARN) $(FUZZ_SAN)
FUZZ_RUN        = $(PY) $(FUZZ_SRC_DIR)/run_fuzz.py --dir $(FUZZ_DIR) --regressions $(FUZZ_SRC_DIR)/regressions \
                  --seconds $(FUZZ_SECONDS) --rss-limit-mb $(FUZZ_RSS_MB)
# cantools' generated round-trip checks, renamed so fuzz_codec.c calls them.
FUZZ_CODEC_GEN := $(FUZZ_DIR)/gen/owmr_fuzzer.c
FUZZ_PLANNER_SRC = $(call PLANNER_SRC,search) $(call PLANNER_SRC,local) $(call PLANNER_SRC,input)

.PHONY: fuzz fuzz-build suite-fuzz
SUITES += fuzz

fuzz-build: $(FUZZ_BINS) $(FUZZ_SEEDS)

$(FUZZ_DIR)/fuzz_node_rx: $(FUZZ_SRC_DIR)/fuzz_node.c $(FW_NODE_LINK) $(FW_NODE_HDRS) $(CAN_C_DEPS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FW_NODE_CFLAGS) -o $@ $< $(FW_NODE_LINK)

$(FUZZ_DIR)/fuzz_e2e: $(FUZZ_SRC_DIR)/fuzz_e2e.c $(CAN_E2E_SRC) $(CAN_E2E_HDR) $(CAN_PROTO_H)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -I$(FW_CORE_INC) $(CAN_CFLAGS) -o $@ $< $(CAN_E2E_SRC)

$(FUZZ_CODEC_GEN): $(CAN_DBC) requirements.txt | setup-venv
	@mkdir -p $(@D)
	$(VENV)/bin/cantools generate_c_source --no-floating-point-numbers --generate-fuzzer -o $(@D) \
	  $(CAN_DBC) >/dev/null

# The generated checks are not the project's code: they are compiled without
# its warnings (they print an int with %ld), against the codec in build/gen.
$(FUZZ_DIR)/fuzz_codec: $(FUZZ_SRC_DIR)/fuzz_codec.c $(FUZZ_CODEC_GEN) $(CAN_GEN_C) $(CAN_GEN_H)
	@mkdir -p $(@D)
	$(FUZZ_CC) -std=c11 -O2 -g -w $(FUZZ_SAN) -I$(CAN_GEN_DIR) \
	  -DLLVMFuzzerTestOneInput=owmr_codec_roundtrip -c -o $(FUZZ_DIR)/gen/owmr_fuzzer.o $(FUZZ_CODEC_GEN)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -I$(CAN_GEN_DIR) -o $@ $< $(FUZZ_DIR)/gen/owmr_fuzzer.o $(CAN_GEN_C)

$(FUZZ_DIR)/fuzz_map_load: $(FUZZ_SRC_DIR)/fuzz_map.c $(FUZZ_SRC_DIR)/fuzz_files.c $(FUZZ_PLANNER_SRC) \
                           $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -I$(PLANNER_INC) -I$(WORLD_INC) $(HOSTRT_CFLAGS) -o $@ \
	  $< $(FUZZ_SRC_DIR)/fuzz_files.c $(FUZZ_PLANNER_SRC) $(PLANNER_LIBS)

$(FUZZ_DIR)/fuzz_scenario: $(FUZZ_SRC_DIR)/fuzz_scenario.c $(FUZZ_SRC_DIR)/fuzz_files.c \
                           $(FUZZ_PLANNER_SRC) $(PLANNER_HDR)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -I$(PLANNER_INC) -I$(WORLD_INC) $(HOSTRT_CFLAGS) -o $@ \
	  $< $(FUZZ_SRC_DIR)/fuzz_files.c $(FUZZ_PLANNER_SRC) $(PLANNER_LIBS)

$(FUZZ_SEEDS): $(FUZZ_SRC_DIR)/make_seeds.py $(CAN_DBC) $(wildcard host_sim/maps/*.yaml host_sim/scenarios/*.yaml) \
               | setup-venv
	$(PY) $(FUZZ_SRC_DIR)/make_seeds.py --dbc $(CAN_DBC) --out $(@D)
	@touch $@

fuzz: fuzz-build
	@fail=0; for n in $(FUZZ_NAMES); do $(FUZZ_RUN) $$n || fail=1; done; exit $$fail

# One pytest test per harness, each printing its `fuzz NAME: ...` line.
suite-fuzz: fuzz-build | setup-venv
	@OWMR_FUZZ_RUN="$(FUZZ_RUN)" OWMR_FUZZ_NAMES="$(FUZZ_NAMES)" \
	  $(PY) -m pytest -q $(FUZZ_SRC_DIR) $(call PYTEST_REPORT,fuzz) $(PYTEST_ARGS)
