# The firmware node as a Linux process (firmware/port/posix) and the node
# logic's Unity tests. Included by the top Makefile.
#
#   build/host/owmr-fw      the core + firmware/node + the posix main on the
#                           host runtime (host_runtime.mk), built with
#                           HOST_CFLAGS (ASan/UBSan)
#   build/host/owmr-fw-release  the same, -O2 without sanitizers, for timing
#                           (make owmr-fw-release)
#   make suite-firmware-node   Unity tests of firmware/node without a bus
#
# firmware/node uses the codec generated from the DBC (can_protocol.mk).

FW_NODE_DIR    := firmware/node
FW_POSIX_DIR   := firmware/port/posix
FW_POSIX_BIN   := $(BUILD)/host/owmr-fw
FW_NODE_SRC    := $(FW_NODE_DIR)/node.c
FW_POSIX_SRC   := $(FW_POSIX_DIR)/main.c $(HOSTRT_SRC)
FW_NODE_HDRS   := $(wildcard $(FW_NODE_DIR)/*.h $(FW_CORE_INC)/*.h)
# The node links the core, the protocol's codec and E2E library.
FW_NODE_LINK   := $(FW_NODE_SRC) $(FW_CORE_SRC) $(CAN_E2E_SRC) $(CAN_GEN_C)
FW_NODE_TEST   := $(BUILD)/host/tests/node/test_node
FW_NODE_CFLAGS := -I$(FW_CORE_INC) -I$(FW_NODE_DIR) $(CAN_CFLAGS)

FW_POSIX_REL_BIN := $(BUILD)/host/owmr-fw-release

.PHONY: owmr-fw-posix owmr-fw-release suite-firmware-node
SUITES += firmware-node

owmr-fw-posix: $(FW_POSIX_BIN)

$(FW_POSIX_BIN): $(FW_POSIX_SRC) $(HOSTRT_HDR) $(FW_NODE_LINK) $(FW_NODE_HDRS) $(CAN_C_DEPS)
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -D_DEFAULT_SOURCE $(FW_NODE_CFLAGS) $(HOSTRT_CFLAGS) -o $@ \
	  $(FW_POSIX_SRC) $(FW_NODE_LINK)

owmr-fw-release: $(FW_POSIX_REL_BIN)

$(FW_POSIX_REL_BIN): $(FW_POSIX_SRC) $(HOSTRT_HDR) $(FW_NODE_LINK) $(FW_NODE_HDRS) $(CAN_C_DEPS)
	@mkdir -p $(@D)
	$(HOST_CC) -std=c11 -O2 -g $(HOST_WARN) -D_DEFAULT_SOURCE $(FW_NODE_CFLAGS) $(HOSTRT_CFLAGS) -o $@ \
	  $(FW_POSIX_SRC) $(FW_NODE_LINK)

$(FW_NODE_TEST): tests/firmware/node/test_node.c $(FW_NODE_LINK) $(FW_NODE_HDRS) $(CAN_C_DEPS) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(FW_NODE_CFLAGS) $(UNITY_CFLAGS) -o $@ \
	  $< $(FW_NODE_LINK) $(UNITY_SRC) -lm

suite-firmware-node: $(FW_NODE_TEST)
	@echo "--- $(FW_NODE_TEST)"; $(FW_NODE_TEST)

HOST_TOOLS += $(FW_POSIX_BIN)

# tests/firmware/port/posix/test_fw_cli.py runs the binary.
PYTEST_DEPS += $(FW_POSIX_BIN)
