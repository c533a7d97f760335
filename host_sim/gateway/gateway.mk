# host_sim/gateway: the fault-injecting gateway between two CAN buses
# (docs/faults.md). Included by the top Makefile after lcm.mk, whose LCM types
# (gateway_stats_t) the program logs its counts with.
#
#   gateway.c  the core: the SPEC, the seeded decisions per frame, the counts;
#              no transport, no heap (gateway.h)
#   main.c     the program on SocketCAN and the host runtime (host_runtime.mk)
#
#   build/host_sim/owmr-gateway  ASan + UBSan (HOST_CFLAGS), like every host tool
#   make suite-gateway           Unity tests of the core, without a bus

GW_DIR       := host_sim/gateway
GW_BIN       := $(BUILD)/host_sim/owmr-gateway
GW_CORE_SRC  := $(GW_DIR)/gateway.c
GW_HDR       := $(GW_DIR)/gateway.h
GW_TEST      := $(BUILD)/host_sim/gateway/tests/test_gateway

.PHONY: gateway suite-gateway
gateway: $(GW_BIN)

$(GW_BIN): $(GW_CORE_SRC) $(GW_HDR) $(GW_DIR)/main.c $(HOSTRT_SRC) $(HOSTRT_HDR) $(CAN_GEN_H) \
           $(CAN_PROTO_H) $(LCM_OBJ)
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -D_DEFAULT_SOURCE -I$(GW_DIR) $(CAN_CFLAGS) $(HOSTRT_CFLAGS) $(LCM_INC) \
	  -o $@ $(GW_CORE_SRC) $(GW_DIR)/main.c $(HOSTRT_SRC) $(LCM_OBJ) $(LCM_LIB)

HOST_TOOLS  += $(GW_BIN)
PYTEST_DEPS += $(GW_BIN)
# The loop suite's fault runs (tests/loop/test_faults_loop.py) start it.
suite-loop: $(GW_BIN)

SUITES += gateway
$(GW_TEST): tests/host_sim/gateway/test_gateway.c $(GW_CORE_SRC) $(GW_HDR) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -I$(GW_DIR) $(UNITY_CFLAGS) -o $@ $< $(GW_CORE_SRC) $(UNITY_SRC) -lm

suite-gateway: $(GW_TEST)
	@echo "--- $(GW_TEST)"; $(GW_TEST)

# ---- make soak: randomised fault campaigns over the p2p task (not in make test) ----
# owmr soak (tools/owmr/soak.py, docs/faults.md) on two buses; SOAK_ARGS="--seeds 1,2".
SOAK_ARGS ?=
.PHONY: soak
soak: $(GW_BIN) $(WORLD_BIN) $(FW_POSIX_BIN) $(LCM_PY_STAMP) | setup-venv
	@$(VENV)/bin/owmr vcan --buses 2 --timeout 3600 -- $(VENV)/bin/owmr soak $(SOAK_ARGS)
