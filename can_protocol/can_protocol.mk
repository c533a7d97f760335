# can_protocol: the C codec generated from the DBC, and the shared vectors'
# Unity suite. Included by the top Makefile.
#
# build/gen/owmr.{c,h} are generated at build time with the venv's pinned
# cantools (requirements.txt), without floating point for the firmware. They
# are never edited or committed. The generated *_is_in_phys_range(double)
# helpers are left unused: target builds compile with -ffunction-sections
# -fdata-sections and link with --gc-sections so no soft-float code is linked.

CAN_DBC        := can_protocol/owmr.dbc
CAN_GEN_DIR    := $(BUILD)/gen
CAN_GEN_C      := $(CAN_GEN_DIR)/owmr.c
CAN_GEN_H      := $(CAN_GEN_DIR)/owmr.h
CAN_VECTORS    := $(sort $(wildcard can_protocol/vectors/*.json))
CAN_VECTORS_H  := $(CAN_GEN_DIR)/owmr_vectors.h
CAN_VEC_TEST   := $(BUILD)/host/tests/can_protocol/test_vectors

.PHONY: can-codec suite-can-protocol can-vectors
SUITES += can-protocol

can-codec: $(CAN_GEN_C)

$(CAN_GEN_H): $(CAN_GEN_C)
$(CAN_GEN_C): $(CAN_DBC) requirements.txt | setup-venv
	@mkdir -p $(@D)
	$(VENV)/bin/cantools generate_c_source --no-floating-point-numbers -o $(@D) $(CAN_DBC) >/dev/null
	@touch $(CAN_GEN_H) $@

$(CAN_VECTORS_H): can_protocol/tools/vectors_to_c.py $(CAN_VECTORS) | setup-venv
	@mkdir -p $(@D)
	$(PY) can_protocol/tools/vectors_to_c.py $@ $(CAN_VECTORS)

$(CAN_VEC_TEST): tests/can_protocol/test_vectors.c $(CAN_GEN_C) $(CAN_GEN_H) $(CAN_VECTORS_H) \
                 firmware/core/src/e2e.c firmware/core/include/e2e.h | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -Ifirmware/core/include -I$(CAN_GEN_DIR) $(UNITY_CFLAGS) \
	  -o $@ $< $(CAN_GEN_C) firmware/core/src/e2e.c $(UNITY_SRC)

suite-can-protocol: $(CAN_VEC_TEST)
	@$(CAN_VEC_TEST)

# Rewrites the committed vectors from the DBC (independent packing, crccheck CRC).
can-vectors: | setup-venv
	$(PY) can_protocol/tools/gen_vectors.py
