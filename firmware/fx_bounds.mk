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
