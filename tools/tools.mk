# The closed loop: loop tests on a virtual CAN bus, `make demo` and `make bench-loop`.
# Everything on the bus runs through `owmr vcan`, natively where the kernel has
# SocketCAN and in a throwaway QEMU guest elsewhere (docs/vcan.md).

OWMR        := $(VENV)/bin/owmr
LOOP_BINS   := $(BUILD)/host/owmr-fw $(BUILD)/host_sim/owmr-world

.PHONY: demo suite-loop bench-loop bench-world sweep-reference
SUITES += loop

# One runner (one guest boot) serves the whole loop suite.
suite-loop: $(LOOP_BINS) $(FW_SLCAN_ELF) | setup-venv
	@$(OWMR) vcan --buses 2 --timeout 2400 -- $(PY) -m pytest -q -m bus tests/loop tests/firmware/port/posix $(call PYTEST_REPORT,loop) $(PYTEST_ARGS)

# FIRMWARE=pil: the board image on an emulated STM32F405 instead of the Linux build (docs/pil.md).
FIRMWARE ?= posix
DEMO_FW  := $(if $(filter pil,$(FIRMWARE)),$(FW_SLCAN_ELF),)

demo: setup $(LOOP_BINS) $(DEMO_FW)
	@$(OWMR) vcan --timeout 1800 -- $(OWMR) demo --out $(OUT)/demo --firmware $(FIRMWARE)

# The bus suites with one busy loop per core beside them (docs/lockstep.md):
# the lockstep tests must pass there as they do on an idle machine.
BUS_SUITES := plant-bus loop vcan
.PHONY: test-under-load
test-under-load: setup
	@$(PY) tools/under_load.py -- $(PY) tests/run_suites.py --logs $(TEST_LOGS) $(BUS_SUITES)

bench-loop: setup $(LOOP_BINS)
	@$(OWMR) vcan --timeout 1800 -- $(PY) tools/bench_loop.py --out $(OUT)/bench-loop

# One-shot `owmr send estop` against `python -c "import can"`, medians and their ratio
# (docs/vcan.md: natively or in the guest), on a bus without firmware and on one with
# owmr-fw answering. BENCH_SEND_ARGS="--runs 15" and the like.
.PHONY: bench-send
bench-send: setup $(BUILD)/host/owmr-fw
	@$(OWMR) vcan --buses 2 --timeout 1800 -- $(PY) tools/bench_send.py --firmware $(BUILD)/host/owmr-fw $(BENCH_SEND_ARGS)

# The RMS tracking error of the moving references against their parameters, BLS and PID
# over the bus (docs/controller.md "Moving references"): about 15 minutes.
sweep-reference: setup $(LOOP_BINS)
	@$(OWMR) vcan --timeout 3600 -- $(PY) tools/reference_sweep.py --out $(OUT)/reference-sweep

# Lockstep speed with the firmware on an emulated STM32F405 against owmr-fw, and the
# frames per second through its serial line (docs/pil.md).
.PHONY: bench-pil
bench-pil: setup $(LOOP_BINS) $(FW_SLCAN_ELF)
	@$(OWMR) vcan --timeout 3600 -- $(PY) tools/bench_pil.py --out $(OUT)/bench-pil $(BENCH_PIL_ARGS)

# The world's lockstep speed and bus load for fleets of 1..16 robots (16 need 4 buses).
bench-world: setup $(LOOP_BINS)
	@$(OWMR) vcan --buses 4 --timeout 3600 -- $(PY) tools/bench_world.py --out $(OUT)/bench-world $(BENCH_WORLD_ARGS)

# The paper's section 5 regenerated into out/reproduce/ (report.md, figures/, summary.json;
# docs/reproduce.md): SIL sweeps on the local cores, the planners, the fair controller
# comparison and the headline runs over the bus. REPRODUCE_ARGS="--stages report" and the like.
.PHONY: reproduce
reproduce: setup $(LOOP_BINS) $(FW_POSIX_REL_BIN) $(WORLD_REL_BIN) $(FAHP_PLANNER_REL_BIN) $(SIL_REL_BIN)
	@$(OWMR) reproduce --out $(OUT)/reproduce $(REPRODUCE_ARGS)

# BLS against PID, both tuned by the same rule, on held-out tasks and under model errors
# (docs/controller.md "Fair comparison"): SIL runs on the local cores, about 6 minutes on two.
# COMPARE_ARGS="--budget 5 --seeds 101-105" and the like for a quick run.
.PHONY: compare
compare: setup $(SIL_REL_BIN)
	@$(OWMR) compare --out $(OUT)/compare $(COMPARE_ARGS)
