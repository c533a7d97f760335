# host_sim/lcm: the LCM types of the simulation (host_sim/lcm/*.lcm), generated
# at build time by lcm-gen, for C into build/gen/lcm/ and for Python into
# build/gen/lcm_py/ (package owmr_lcmtypes.owmr, loaded by
# tools/owmr/lcm_types.py). liblcm, its headers and lcm-gen come from the PyPI
# lcm wheel in the venv. Included by the top Makefile before the planner and
# the world, which both publish on LCM.

LCM_GEN        := $(VENV)/bin/lcm-gen
LCM_SITE        = $(shell $(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
LCM_TYPES      := $(sort $(wildcard host_sim/lcm/*.lcm))
LCM_C_DIR      := $(BUILD)/gen/lcm
LCM_PY_DIR     := $(BUILD)/gen/lcm_py
LCM_C_SRC      := $(patsubst host_sim/lcm/%.lcm,$(LCM_C_DIR)/owmr_%.c,$(LCM_TYPES))
LCM_C_STAMP    := $(LCM_C_DIR)/.stamp
LCM_PY_STAMP   := $(LCM_PY_DIR)/.stamp
# LCM's headers and lcm-gen's output are not -Wconversion clean: they are
# included as system headers, and the generated .c compiled without -Wconversion.
LCM_INC         = -isystem $(LCM_SITE)/include -isystem $(LCM_C_DIR)
LCM_LIB         = -L$(LCM_SITE)/lib -Wl,-rpath,$(LCM_SITE)/lib -llcm
LCM_OBJ        := $(BUILD)/host_sim/lcm_types.o

$(LCM_C_STAMP): $(LCM_TYPES) | setup-venv
	@rm -rf $(LCM_C_DIR) && mkdir -p $(LCM_C_DIR)
	$(LCM_GEN) -c --c-cpath $(LCM_C_DIR) --c-hpath $(LCM_C_DIR) $(LCM_TYPES)
	@touch $@

$(LCM_C_SRC): $(LCM_C_STAMP)

$(LCM_PY_STAMP): $(LCM_TYPES) | setup-venv
	@rm -rf $(LCM_PY_DIR) && mkdir -p $(LCM_PY_DIR)
	$(LCM_GEN) -p --ppath $(LCM_PY_DIR) --package-prefix owmr_lcmtypes $(LCM_TYPES)
	@touch $@

$(LCM_OBJ): $(LCM_C_STAMP)
	@mkdir -p $(@D)
	cat $(LCM_C_SRC) > $(BUILD)/host_sim/lcm_types.c
	$(HOST_CC) $(filter-out -Wconversion,$(HOST_CFLAGS)) $(LCM_INC) -c -o $@ $(BUILD)/host_sim/lcm_types.c

# The same types at -O2 without sanitizers, for the release programs (the SIL's,
# and the world and planner that `make reproduce` runs on the bus).
LCM_REL_OBJ    := $(BUILD)/host_sim/release/lcm_types.o
$(LCM_REL_OBJ): $(LCM_OBJ)
	@mkdir -p $(@D)
	$(HOST_CC) -std=c11 -O2 -g $(filter-out -Wconversion,$(HOST_WARN)) $(LCM_INC) -c -o $@ \
	  $(BUILD)/host_sim/lcm_types.c

.PHONY: lcm-types
lcm-types: $(LCM_C_STAMP) $(LCM_PY_STAMP)
PYTEST_DEPS += $(LCM_PY_STAMP)
