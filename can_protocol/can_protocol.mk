# can_protocol: the DBC, the E2E library, and what is generated from the DBC.
# Included first by the top Makefile: every other layer uses these names.
#
#   build/gen/owmr.{c,h}          the codec, by the pinned cantools, without
#                                 floating point for the firmware
#   build/gen/owmr_protocol.h     the protocol facts cantools does not emit
#   build/gen/owmr_protocol.py    (identifier rule, Data IDs, cycle times, scales,
#                                 value tables), by can_protocol/tools/gen_protocol.py
#   can_protocol/src/e2e.c        CRC-8/SAE-J1850 and the alive counter (C, no heap)
#
# Nothing generated is edited or committed. The generated
# *_is_in_phys_range(double) helpers are left unused: target builds compile
# with -ffunction-sections -fdata-sections and link with --gc-sections so no
# soft-float code is linked.

CAN_DBC        := can_protocol/owmr.dbc
CAN_INC        := can_protocol/include
CAN_E2E_SRC    := can_protocol/src/e2e.c
CAN_E2E_HDR    := $(CAN_INC)/e2e.h
CAN_GEN_DIR    := $(BUILD)/gen
CAN_GEN_C      := $(CAN_GEN_DIR)/owmr.c
CAN_GEN_H      := $(CAN_GEN_DIR)/owmr.h
CAN_PROTO_H    := $(CAN_GEN_DIR)/owmr_protocol.h
CAN_PROTO_PY   := $(CAN_GEN_DIR)/owmr_protocol.py
CAN_GEN_TOOL   := can_protocol/tools/gen_protocol.py
# Everything a C user of the protocol depends on, and its include flags.
CAN_C_DEPS     := $(CAN_GEN_C) $(CAN_GEN_H) $(CAN_PROTO_H) $(CAN_E2E_SRC) $(CAN_E2E_HDR)
CAN_CFLAGS     := -I$(CAN_INC) -I$(CAN_GEN_DIR)
CAN_VECTORS    := $(sort $(wildcard can_protocol/vectors/*.json))
CAN_VECTORS_H  := $(CAN_GEN_DIR)/owmr_vectors.h
CAN_SEQUENCES  := can_protocol/vectors/e2e_rx/sequences.json
CAN_SEQUENCES_H := $(CAN_GEN_DIR)/owmr_e2e_sequences.h
CAN_TEST_DIR   := $(BUILD)/host/tests/can_protocol
CAN_TESTS      := $(CAN_TEST_DIR)/test_vectors $(CAN_TEST_DIR)/test_e2e

.PHONY: can-codec suite-can-protocol can-vectors
SUITES += can-protocol

can-codec: $(CAN_GEN_C) $(CAN_PROTO_H)

$(CAN_GEN_H): $(CAN_GEN_C)
$(CAN_GEN_C): $(CAN_DBC) requirements.txt | setup-venv
	@mkdir -p $(@D)
	$(VENV)/bin/cantools generate_c_source --no-floating-point-numbers -o $(@D) $(CAN_DBC) >/dev/null
	@touch $(CAN_GEN_H) $@

$(CAN_PROTO_PY): $(CAN_PROTO_H)
$(CAN_PROTO_H): $(CAN_DBC) $(CAN_GEN_TOOL) | setup-venv
	$(PY) $(CAN_GEN_TOOL) $(CAN_DBC) $(CAN_PROTO_H) $(CAN_PROTO_PY)

$(CAN_VECTORS_H): can_protocol/tools/vectors_to_c.py $(CAN_VECTORS) | setup-venv
	@mkdir -p $(@D)
	$(PY) can_protocol/tools/vectors_to_c.py $@ $(CAN_VECTORS)

# The receiver sequences, written by hand from the rules, for the Unity suite.
$(CAN_SEQUENCES_H): can_protocol/tools/sequences_to_c.py $(CAN_SEQUENCES) | setup-venv
	@mkdir -p $(@D)
	$(PY) can_protocol/tools/sequences_to_c.py $@ $(CAN_SEQUENCES)

# The E2E library's own tests need only the library; the vector tests check
# the generated codec and identifier rule against the independent vectors,
# and the receiver against the shared sequences.
$(CAN_TEST_DIR)/%: tests/can_protocol/%.c $(CAN_C_DEPS) $(CAN_VECTORS_H) $(CAN_SEQUENCES_H) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -Ifirmware/core/include $(CAN_CFLAGS) $(UNITY_CFLAGS) \
	  -o $@ $< $(CAN_GEN_C) $(CAN_E2E_SRC) $(UNITY_SRC)

suite-can-protocol: $(CAN_TESTS)
	@fail=0; for t in $(CAN_TESTS); do echo "--- $$t"; $$t || fail=1; done; exit $$fail

# Rewrites the committed vectors from the DBC (independent packing, crccheck CRC).
can-vectors: | setup-venv
	$(PY) can_protocol/tools/gen_vectors.py

PYTEST_DEPS += $(CAN_PROTO_PY)
