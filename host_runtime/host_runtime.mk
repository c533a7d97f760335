# host_runtime: what every owmr host program on Linux shares (owmr-fw,
# owmr-plant, owmr-planner): the SocketCAN socket, the monotonic clock, the
# stop signals, the command-line style and number parsers. docs/host-runtime.md.
# Included by the top Makefile right after can_protocol/can_protocol.mk.
#
#   HOSTRT_SRC, HOSTRT_HDR   compiled into each program, with HOSTRT_CFLAGS
#   HOSTRT_LAYOUT_H          header only: the layout tables the shared libraries
#                            export for their ctypes bindings (owmr.ctypes_layout)
#   make suite-host-runtime  Unity tests of the parts that need no CAN bus

HOSTRT_DIR    := host_runtime
HOSTRT_SRC    := $(HOSTRT_DIR)/socketcan.c $(HOSTRT_DIR)/clock.c $(HOSTRT_DIR)/signals.c $(HOSTRT_DIR)/cli.c
HOSTRT_HDR    := $(HOSTRT_SRC:.c=.h)
HOSTRT_CFLAGS := -I$(HOSTRT_DIR)
HOSTRT_LAYOUT_H := $(HOSTRT_DIR)/ctypes_layout.h
HOSTRT_TEST   := $(BUILD)/host/tests/host_runtime/test_host_runtime

.PHONY: suite-host-runtime
SUITES += host-runtime

# UNITY_SRC and UNITY_CFLAGS come from firmware/firmware.mk (included later:
# they are only used in the recipe).
$(HOSTRT_TEST): tests/host_runtime/test_host_runtime.c $(HOSTRT_SRC) $(HOSTRT_HDR) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(HOSTRT_CFLAGS) $(UNITY_CFLAGS) -o $@ $< $(HOSTRT_SRC) $(UNITY_SRC) -lm

suite-host-runtime: $(HOSTRT_TEST)
	@echo "--- $(HOSTRT_TEST)"; $(HOSTRT_TEST)
