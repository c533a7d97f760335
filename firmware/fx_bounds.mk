# Error-bound measurement of the Q16.16 library against libm (the numbers
# written in firmware/core/include/fx.h). Not part of `make test`: it sweeps
# millions of inputs per function. FX_BOUNDS_STRIDE sets the sweep step over
# the 2^32 inputs (default 251).

FX_BOUNDS_BIN    := $(BUILD)/host/measure_fx_bounds
FX_BOUNDS_STRIDE ?= 251

.PHONY: measure-fx-bounds

$(FX_BOUNDS_BIN): tests/firmware/core/measure_fx_bounds.c $(FW_CORE_SRC) $(wildcard $(FW_CORE_INC)/*.h)
	@mkdir -p $(@D)
	$(HOST_CC) -std=gnu11 -O2 -g $(HOST_WARN) -I$(FW_CORE_INC) -o $@ $< firmware/core/src/fx.c -lm

measure-fx-bounds: $(FX_BOUNDS_BIN)
	$(FX_BOUNDS_BIN) $(FX_BOUNDS_STRIDE)

# Instructions per call of the fx and kin functions on the Cortex-M4 (qemu,
# one instruction per block, exec log between marks). Uses the target
# toolchain settings and the semihosting start-up of firmware/target.mk.
FX_COST_ELF := $(BUILD)/target/fx_cost/measure_fx_cost.elf

.PHONY: measure-fx-cost

$(FX_COST_ELF): tests/firmware/core/measure_fx_cost.c $(FW_CORE_SRC) $(wildcard $(FW_CORE_INC)/*.h) \
                $(BUILD)/target/semihost/startup.o firmware/port/cortex-m/mps2_an386.ld
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -I$(FW_CORE_INC) $(ARM_LDFLAGS) --specs=rdimon.specs \
	  -Tfirmware/port/cortex-m/mps2_an386.ld -o $@ $< $(BUILD)/target/semihost/startup.o $(FW_CORE_SRC)

measure-fx-cost: $(FX_COST_ELF) | setup-venv
	@$(PY) tests/firmware/core/measure_fx_cost.py --elf $(FX_COST_ELF) --nm $(ARM_NM) --qemu "$(QEMU_SEMI)"
