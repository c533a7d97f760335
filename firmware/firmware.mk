# firmware/core on the host: every core module's Unity tests, built with
# warnings as errors under ASan and UBSan. Included by the top Makefile.
#
# Each tests/firmware/core/test_<module>.c is one Unity binary with its own
# main(); it is linked with every core source and Unity.

FW_CORE_INC   := firmware/core/include
FW_CORE_SRC   := $(sort $(wildcard firmware/core/src/*.c))
FW_CORE_TESTS := $(sort $(wildcard tests/firmware/core/test_*.c))
FW_HOST_DIR   := $(BUILD)/host
FW_HOST_BINS  := $(patsubst tests/firmware/core/%.c,$(FW_HOST_DIR)/tests/%,$(FW_CORE_TESTS))
UNITY_SRC     := $(UNITY_DIR)/src/unity.c
UNITY_CFLAGS  := -I$(UNITY_DIR)/src -DUNITY_INCLUDE_DOUBLE

.PHONY: test-firmware-host suite-firmware-host
SUITES += firmware-host

# test_checksum covers the protocol's E2E library too (host against target).
$(FW_HOST_DIR)/tests/%: tests/firmware/core/%.c $(FW_CORE_SRC) $(CAN_E2E_SRC) $(CAN_E2E_HDR) \
                        $(wildcard $(FW_CORE_INC)/*.h tests/firmware/core/*.h) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -I$(FW_CORE_INC) -I$(CAN_INC) -Itests/firmware/core $(UNITY_CFLAGS) \
	  -o $@ $< $(FW_CORE_SRC) $(CAN_E2E_SRC) $(UNITY_SRC) -lm

test-firmware-host: $(FW_HOST_BINS)
	@fail=0; for t in $(FW_HOST_BINS); do echo "--- $$t"; $$t || fail=1; done; exit $$fail

suite-firmware-host: test-firmware-host

# The core as a shared library, for the pytest comparisons against the
# double-precision reference model (ctypes). No sanitizers: it is loaded by Python.
# The test-only core_layout.c adds the structures' layout table (core_layout()).
FW_CORE_LIB := $(FW_HOST_DIR)/libowmr_core.so
FW_CORE_LAYOUT := tests/firmware/core/core_layout.c
PYTEST_DEPS += $(FW_CORE_LIB)

$(FW_CORE_LIB): $(FW_CORE_SRC) $(FW_CORE_LAYOUT) $(wildcard $(FW_CORE_INC)/*.h) $(HOSTRT_LAYOUT_H)
	@mkdir -p $(@D)
	$(HOST_CC) -std=c11 -O2 -g $(HOST_WARN) -fPIC -shared -I$(FW_CORE_INC) $(HOSTRT_CFLAGS) -o $@ \
	  $(FW_CORE_SRC) $(FW_CORE_LAYOUT)
