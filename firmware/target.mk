# The Cortex-M4 target: the firmware images (the CAN node), the core's and the
# node's Unity suites on an emulated Cortex-M4, the port's host tests, and the
# firmware benchmark. Included by the top Makefile; docs/target.md and
# docs/firmware-image.md explain the choices.
#
#   make firmware        build/target/owmr-fw.elf (bxCAN) and owmr-fw-slcan.elf
#                        (serial line), each with .bin and .map; flash/RAM
#                        against the budgets; the shared objects' hashes
#   make test-target     every tests/firmware/core/test_*.c on qemu mps2-an386,
#                        host/target checksum comparison, soft-float check
#   make suite-firmware-port   bxCAN driver tests on the host (ASan/UBSan)
#   make bench-firmware  sizes and instructions per control step

ARM_PREFIX   ?= arm-none-eabi-
ARM_CC       := $(ARM_PREFIX)gcc
ARM_NM       := $(ARM_PREFIX)nm
ARM_SIZE     := $(ARM_PREFIX)size
ARM_OBJCOPY  := $(ARM_PREFIX)objcopy
QEMU_ARM     ?= qemu-system-arm
QEMU_TIMEOUT ?= 600

# Integer-only core: soft-float ABI, so any float or double operation that
# slips into the core becomes an __aeabi_f*/__aeabi_d* call the symbol check
# sees (with the FPU enabled it would be an inline VFP instruction instead).
ARM_ARCH     := -mcpu=cortex-m4 -mthumb -mfloat-abi=soft
ARM_OPT      ?= -O2
ARM_CFLAGS   := -std=c11 $(ARM_OPT) -g $(ARM_ARCH) -ffunction-sections -fdata-sections \
                -fno-common $(HOST_WARN)
ARM_LDFLAGS  := $(ARM_ARCH) $(ARM_OPT) -nostartfiles -Wl,--gc-sections

FW_PORT_DIR  := firmware/port/cortex-m
TGT_DIR      := $(BUILD)/target
TGT_TOOL     := $(PY) $(FW_PORT_DIR)/target_tool.py

FW_CORE_HDRS := $(wildcard $(FW_CORE_INC)/*.h)
FW_PORT_HDRS := $(wildcard $(FW_PORT_DIR)/*.h)
# The archive holds the core and the protocol's E2E library, which the node links.
TGT_CORE_OBJ := $(patsubst firmware/core/src/%.c,$(TGT_DIR)/core/%.o,$(FW_CORE_SRC)) \
                $(patsubst can_protocol/src/%.c,$(TGT_DIR)/proto/%.o,$(CAN_E2E_SRC))
TGT_CORE_LIB := $(TGT_DIR)/libowmr_core.a
TGT_CORE_CI  := $(TGT_CORE_OBJ:.o=.ci)
# motion.c dispatches to the controllers through a table; the stack depth
# follows these entries where gcc only records a call through a pointer.
MOTION_TABLE_FNS := bls_ctrl_step pid_ctrl_step bls_ctrl_reset pid_ctrl_reset

.PHONY: firmware test-target suite-firmware-target suite-firmware-port test-firmware-port \
        bench-firmware softfloat-check
SUITES += firmware-target firmware-port

# ---- the core, cross-compiled --------------------------------------------------
$(TGT_DIR)/core/%.o: firmware/core/src/%.c $(FW_CORE_HDRS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -fcallgraph-info=su -I$(FW_CORE_INC) -c -o $@ $<

$(TGT_DIR)/proto/%.o: can_protocol/src/%.c $(CAN_E2E_HDR) $(FW_CORE_HDRS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -fcallgraph-info=su -I$(FW_CORE_INC) -I$(CAN_INC) -c -o $@ $<

$(TGT_CORE_LIB): $(TGT_CORE_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	$(ARM_PREFIX)gcc-ar rcs $@ $^

# ---- the firmware images ----------------------------------------------------------
# Two images from one set of objects, apart from the transport (can_port.h):
#   owmr-fw.elf        can_port_bxcan.o + bxcan.o   CAN1, for a board
#   owmr-fw-slcan.elf  can_port_slcan.o + slcan.o + usart.o   serial-line CAN
#                      on USART1, for qemu's netduinoplus2 and a USB-UART
# The core archive, the node and the generated codec are compiled once and
# linked into both; `target_tool.py objects` checks from the two map files
# that every shared input object is the same file with the same hash.
FW_COMMON_SRC := $(addprefix $(FW_PORT_DIR)/,startup.c main.c clock.c systick.c iwdg.c boot_config.c)
FW_COMMON_OBJ := $(patsubst $(FW_PORT_DIR)/%.c,$(TGT_DIR)/fw/%.o,$(FW_COMMON_SRC)) \
                 $(TGT_DIR)/node/node.o $(TGT_DIR)/node/owmr.o
FW_BXCAN_OBJ  := $(TGT_DIR)/fw/can_port_bxcan.o $(TGT_DIR)/fw/bxcan.o
FW_SLCAN_OBJ  := $(TGT_DIR)/fw/can_port_slcan.o $(TGT_DIR)/fw/slcan.o $(TGT_DIR)/fw/usart.o
FW_ELF        := $(TGT_DIR)/owmr-fw.elf
FW_SLCAN_ELF  := $(TGT_DIR)/owmr-fw-slcan.elf
TGT_NODE_DIR  := firmware/node
TGT_NODE_HDRS := $(wildcard $(TGT_NODE_DIR)/*.h)
FW_IMAGE_CFLAGS := -I$(FW_PORT_DIR) -I$(FW_CORE_INC) -I$(TGT_NODE_DIR) $(CAN_CFLAGS)
# Budgets of a whole image with the node (issue 11).
FW_FLASH_BUDGET := 32768
FW_RAM_BUDGET   := 8192

$(TGT_DIR)/fw/%.o: $(FW_PORT_DIR)/%.c $(FW_PORT_HDRS) $(FW_CORE_HDRS) $(TGT_NODE_HDRS) $(CAN_PROTO_H) $(CAN_GEN_C)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) $(FW_IMAGE_CFLAGS) -c -o $@ $<

$(TGT_DIR)/node/node.o: $(TGT_NODE_DIR)/node.c $(TGT_NODE_HDRS) $(FW_CORE_HDRS) $(CAN_C_DEPS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -fcallgraph-info=su -I$(FW_CORE_INC) -I$(TGT_NODE_DIR) $(CAN_CFLAGS) -c -o $@ $<

# The generated codec: its unused *_is_in_phys_range(double) functions are
# dropped by --gc-sections (the soft-float check of the image proves it).
$(TGT_DIR)/node/owmr.o: $(CAN_GEN_C) $(CAN_GEN_H)
	@mkdir -p $(@D)
	$(ARM_CC) $(filter-out -Wconversion,$(ARM_CFLAGS)) $(CAN_CFLAGS) -c -o $@ $<

# No heap and no semihosting: newlib-nano only for what the compiler may call
# (memset/memcpy); nothing provides _sbrk, so a malloc fails the link.
define FW_LINK
	$(ARM_CC) $(ARM_LDFLAGS) --specs=nano.specs -T$(FW_PORT_DIR)/stm32f4.ld \
	  -Wl,-Map=$(@:.elf=.map) -o $@ $(1) $(TGT_CORE_LIB)
	$(ARM_OBJCOPY) -O binary $@ $(@:.elf=.bin)
endef

$(FW_ELF): $(FW_COMMON_OBJ) $(FW_BXCAN_OBJ) $(TGT_CORE_LIB) $(FW_PORT_DIR)/stm32f4.ld
	$(call FW_LINK,$(FW_COMMON_OBJ) $(FW_BXCAN_OBJ))

$(FW_SLCAN_ELF): $(FW_COMMON_OBJ) $(FW_SLCAN_OBJ) $(TGT_CORE_LIB) $(FW_PORT_DIR)/stm32f4.ld
	$(call FW_LINK,$(FW_COMMON_OBJ) $(FW_SLCAN_OBJ))

# tests/tools/test_mcu.py boots the serial-line image; the PIL tools boot it too.
PYTEST_DEPS += $(FW_SLCAN_ELF)

firmware: $(FW_ELF) $(FW_SLCAN_ELF) | setup-venv
	@$(TGT_TOOL) size --elf $(FW_ELF) --core $(TGT_CORE_LIB) --map $(TGT_DIR)/owmr-fw.map \
	  --instance motion --callgraph $(TGT_CORE_CI) --indirect $(MOTION_TABLE_FNS)
	@$(TGT_TOOL) budget --flash $(FW_FLASH_BUDGET) --ram $(FW_RAM_BUDGET) $(FW_ELF) $(FW_SLCAN_ELF)
	@$(TGT_TOOL) objects $(addprefix --transport ,$(notdir $(FW_BXCAN_OBJ) $(FW_SLCAN_OBJ))) \
	  $(TGT_DIR)/owmr-fw.map $(TGT_DIR)/owmr-fw-slcan.map
	@$(TGT_TOOL) softfloat --nm $(ARM_NM) $(FW_ELF) $(FW_SLCAN_ELF) $(TGT_CORE_OBJ)

# ---- the core's Unity suite on qemu mps2-an386 ---------------------------------------
TGT_TEST_SRC := $(FW_CORE_TESTS) tests/can_protocol/test_e2e.c
TGT_TEST_NODE_ELF := $(TGT_DIR)/tests/firmware/node/test_node.elf
TGT_TEST_ELF := $(patsubst tests/%.c,$(TGT_DIR)/tests/%.elf,$(TGT_TEST_SRC)) $(TGT_TEST_NODE_ELF)
TGT_SEMI_OBJ := $(TGT_DIR)/semihost/startup.o $(TGT_DIR)/semihost/unity.o
# Test code may use doubles and libm (reference values); only the core must not.
# OWMR_TARGET lets a test shorten an exhaustive sweep on the emulator.
# Format warnings stay warnings here: int32_t is long on arm-none-eabi, so a
# "%d" that is exact on both machines would otherwise stop the build.
TGT_TEST_CFLAGS := $(filter-out -Wconversion,$(ARM_CFLAGS)) -Wno-error=format -DUNITY_INCLUDE_DOUBLE -DOWMR_TARGET=1

$(TGT_DIR)/semihost/startup.o: $(FW_PORT_DIR)/startup.c $(FW_PORT_HDRS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -DOWMR_SEMIHOST -I$(FW_PORT_DIR) -c -o $@ $<

$(TGT_DIR)/semihost/unity.o: $(UNITY_SRC) | setup-unity
	@mkdir -p $(@D)
	$(ARM_CC) $(TGT_TEST_CFLAGS) -I$(UNITY_DIR)/src -c -o $@ $<

$(TGT_DIR)/tests/%.elf: tests/%.c $(TGT_CORE_LIB) $(TGT_SEMI_OBJ) $(FW_PORT_DIR)/mps2_an386.ld \
                        $(wildcard tests/firmware/core/*.h) | setup-unity
	@mkdir -p $(@D)
	$(ARM_CC) $(TGT_TEST_CFLAGS) -I$(FW_CORE_INC) -I$(CAN_INC) -Itests/firmware/core -I$(UNITY_DIR)/src \
	  $(ARM_LDFLAGS) --specs=rdimon.specs -T$(FW_PORT_DIR)/mps2_an386.ld -o $@ \
	  $< $(TGT_SEMI_OBJ) $(TGT_CORE_LIB) -lm

# The node's suite on the target, linked with the image's own node and codec
# objects (TGT_TEST_NODE_ELF is listed in TGT_TEST_ELF above).
$(TGT_TEST_NODE_ELF): tests/firmware/node/test_node.c $(TGT_DIR)/node/node.o $(TGT_DIR)/node/owmr.o \
                      $(TGT_CORE_LIB) $(TGT_SEMI_OBJ) $(FW_PORT_DIR)/mps2_an386.ld $(TGT_NODE_HDRS) | setup-unity
	@mkdir -p $(@D)
	$(ARM_CC) $(TGT_TEST_CFLAGS) -I$(FW_CORE_INC) -I$(TGT_NODE_DIR) $(CAN_CFLAGS) -I$(UNITY_DIR)/src \
	  $(ARM_LDFLAGS) --specs=rdimon.specs -T$(FW_PORT_DIR)/mps2_an386.ld -o $@ \
	  $< $(TGT_DIR)/node/node.o $(TGT_DIR)/node/owmr.o $(TGT_SEMI_OBJ) $(TGT_CORE_LIB) -lm

# qemu's exit status is the program's exit() status (semihosting SYS_EXIT).
QEMU_SEMI := $(QEMU_ARM) -M mps2-an386 -nographic -monitor none -serial none \
             -semihosting-config enable=on,target=native

CHECKSUM_HOST := $(FW_HOST_DIR)/tests/test_checksum

# The serial-line image on qemu's netduinoplus2 (STM32F405; no RCC, CAN or
# IWDG model), USART1 on a unix socket: target_tool.py smoke talks slcan to
# the node (heartbeat, NMT, FwStatus, FwDiag, refused lines).

test-target: $(TGT_TEST_ELF) $(CHECKSUM_HOST) $(TGT_CORE_LIB) $(FW_ELF) $(FW_SLCAN_ELF) | setup-venv
	@mkdir -p $(TGT_DIR)/logs
	@fail=0; for t in $(TGT_TEST_ELF); do \
	  echo "--- qemu mps2-an386: $$t"; \
	  log=$(TGT_DIR)/logs/$$(basename $$t .elf).log; \
	  timeout $(QEMU_TIMEOUT) $(QEMU_SEMI) -kernel $$t > $$log 2>&1; rc=$$?; \
	  cat $$log; \
	  if [ $$rc -ne 0 ]; then echo "$$t: emulator exited $$rc"; fail=1; fi; \
	done; \
	echo "--- host checksums: $(CHECKSUM_HOST)"; \
	$(CHECKSUM_HOST) > $(TGT_DIR)/logs/test_checksum.host.log 2>&1 || { cat $(TGT_DIR)/logs/test_checksum.host.log; fail=1; }; \
	$(TGT_TOOL) checksums $(TGT_DIR)/logs/test_checksum.host.log $(TGT_DIR)/logs/test_checksum.log || fail=1; \
	echo "--- no soft float: $(FW_ELF)"; \
	$(TGT_TOOL) softfloat --nm $(ARM_NM) --self-test $(ARM_CC) $(FW_ELF) $(FW_SLCAN_ELF) $(TGT_CORE_OBJ) || fail=1; \
	echo "--- firmware image on qemu netduinoplus2: $(FW_SLCAN_ELF)"; \
	$(TGT_TOOL) smoke --elf $(FW_SLCAN_ELF) --work $(TGT_DIR)/smoke || fail=1; \
	exit $$fail

suite-firmware-target: test-target

softfloat-check: $(TGT_CORE_OBJ) | setup-venv
	@$(TGT_TOOL) softfloat --nm $(ARM_NM) --self-test $(ARM_CC) $(TGT_CORE_OBJ)

# ---- the port on the host: bxCAN driver, slcan codec, boot configuration ----------
FW_PORT_TEST_BIN := $(FW_HOST_DIR)/tests/port/test_bxcan
FW_SLCAN_TEST_BIN := $(FW_HOST_DIR)/tests/port/test_slcan
FW_BOOTCFG_TEST_BIN := $(FW_HOST_DIR)/tests/port/test_boot_config
FW_PORT_TESTS := $(FW_PORT_TEST_BIN) $(FW_SLCAN_TEST_BIN) $(FW_BOOTCFG_TEST_BIN)

$(FW_PORT_TEST_BIN): tests/firmware/port/cortex-m/test_bxcan.c $(FW_PORT_DIR)/bxcan.c $(FW_PORT_HDRS) \
                     $(FW_CORE_HDRS) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -I$(FW_PORT_DIR) -I$(FW_CORE_INC) $(UNITY_CFLAGS) \
	  -o $@ $< $(FW_PORT_DIR)/bxcan.c $(UNITY_SRC)

$(FW_SLCAN_TEST_BIN): tests/firmware/port/cortex-m/test_slcan.c $(FW_PORT_DIR)/slcan.c $(FW_PORT_HDRS) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -I$(FW_PORT_DIR) $(UNITY_CFLAGS) -o $@ $< $(FW_PORT_DIR)/slcan.c $(UNITY_SRC)

# The boot configuration decodes into node_options_t and checks it with the
# node's own node_config_from_options(), so the node and its codec link in.
FW_BOOTCFG_LINK := $(FW_PORT_DIR)/boot_config.c $(FW_PORT_DIR)/clock.c $(FW_PORT_DIR)/bxcan.c \
                   $(TGT_NODE_DIR)/node.c $(FW_CORE_SRC) $(CAN_E2E_SRC) $(CAN_GEN_C)
$(FW_BOOTCFG_TEST_BIN): tests/firmware/port/cortex-m/test_boot_config.c $(FW_BOOTCFG_LINK) $(FW_PORT_HDRS) \
                        $(TGT_NODE_HDRS) $(FW_CORE_HDRS) $(CAN_C_DEPS) | setup-unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(FW_IMAGE_CFLAGS) $(UNITY_CFLAGS) -o $@ $< $(FW_BOOTCFG_LINK) $(UNITY_SRC) -lm

test-firmware-port: $(FW_PORT_TESTS)
	@fail=0; for t in $(FW_PORT_TESTS); do echo "--- $$t"; $$t || fail=1; done; exit $$fail

suite-firmware-port: test-firmware-port

# ---- benchmark ---------------------------------------------------------------------
# Instructions per control step on the target, worst case and median: a bench
# ELF runs a closed-loop point-to-point task and steps on which motion_step's
# limits act together. qemu counts each call twice, and the two counts must agree:
# one instruction per translation block (-singlestep) with every executed
# block logged (-d exec,nochain), and -icount, under which the FPGA counter
# the markers read follows the executed instructions (docs/wcet.md).
# On the host: the same bench under callgrind (x86-64 instructions).
BENCH_SRC      := $(FW_PORT_DIR)/bench_steps.c
BENCH_STEPS    ?= 1500
BENCH_ELF      := $(TGT_DIR)/bench/bench_steps-$(BENCH_STEPS).elf
BENCH_ELF_LTO  := $(TGT_DIR)/bench/bench_steps-lto-$(BENCH_STEPS).elf
BENCH_HOST     := $(TGT_DIR)/bench/bench_steps.host

$(BENCH_ELF): $(BENCH_SRC) $(TGT_CORE_LIB) $(TGT_DIR)/semihost/startup.o $(FW_PORT_DIR)/mps2_an386.ld $(FW_CORE_HDRS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -DBENCH_STEPS=$(BENCH_STEPS) -I$(FW_CORE_INC) $(ARM_LDFLAGS) --specs=rdimon.specs -T$(FW_PORT_DIR)/mps2_an386.ld \
	  -o $@ $< $(TGT_DIR)/semihost/startup.o $(TGT_CORE_LIB)

# The same bench with link-time optimisation over core and bench, so the
# small fx_* functions are inlined across files.
$(BENCH_ELF_LTO): $(BENCH_SRC) $(FW_CORE_SRC) $(TGT_DIR)/semihost/startup.o $(FW_PORT_DIR)/mps2_an386.ld $(FW_CORE_HDRS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -flto -DBENCH_STEPS=$(BENCH_STEPS) -I$(FW_CORE_INC) $(ARM_LDFLAGS) -flto \
	  --specs=rdimon.specs -T$(FW_PORT_DIR)/mps2_an386.ld -o $@ $< $(FW_CORE_SRC) $(TGT_DIR)/semihost/startup.o

$(BENCH_HOST): $(BENCH_SRC) $(FW_CORE_SRC) $(FW_CORE_HDRS)
	@mkdir -p $(@D)
	$(HOST_CC) -std=c11 $(ARM_OPT) -g $(HOST_WARN) -I$(FW_CORE_INC) -o $@ $< $(FW_CORE_SRC)

bench-firmware: $(FW_ELF) $(BENCH_ELF) $(BENCH_ELF_LTO) $(BENCH_HOST) | setup-venv
	@$(TGT_TOOL) size --elf $(FW_ELF) --core $(TGT_CORE_LIB) --map $(TGT_DIR)/owmr-fw.map \
	  --instance motion --callgraph $(TGT_CORE_CI) --indirect $(MOTION_TABLE_FNS)
	@$(TGT_TOOL) bench --qemu "$(QEMU_SEMI)" --elf $(BENCH_ELF) --elf-lto $(BENCH_ELF_LTO) --host $(BENCH_HOST) \
	  --steps $(BENCH_STEPS) --work $(TGT_DIR)/bench --opt="$(ARM_OPT)"
