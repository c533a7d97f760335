# Writing the firmware into a board through OpenOCD (docs/target.md "Flashing").
# Included by the top Makefile after firmware/target.mk, whose FW_ELF it flashes.
#
#   make setup-flash   install OpenOCD (Debian package openocd); not part of `make setup`
#   make flash         build and write build/target/owmr-fw.elf, verify it, reset the MCU
#
#   FLASH_ELF=build/target/owmr-fw-slcan.elf   another image (built first if make knows how)
#   OPENOCD_INTERFACE=interface/cmsis-dap.cfg   another probe (default: an ST-Link)
#   OPENOCD_TARGET=target/stm32f4x.cfg          the MCU's script
#   FLASH_SERIAL=...                            one probe of several, by its USB serial number
#   CONFIG="--node-id 2 --autostart"            also the node's boot options (owmr-fw's options)
#                                               into the configuration sector at 0x080E0000

FLASH_ELF         ?= $(FW_ELF)
OPENOCD           ?= openocd
OPENOCD_INTERFACE ?= interface/stlink.cfg
OPENOCD_TARGET    ?= target/stm32f4x.cfg
FLASH_SERIAL      ?=
CONFIG            ?=

.PHONY: flash setup-flash

setup-flash:
	@firmware/setup_flash.sh

# The images make builds are brought up to date first; any other FLASH_ELF is
# taken as it is, and owmr flash refuses it clearly if it is missing.
flash: $(filter $(FW_ELF) $(FW_SLCAN_ELF),$(FLASH_ELF)) | setup-venv
	@$(VENV)/bin/owmr flash $(FLASH_ELF) --openocd $(OPENOCD) --interface $(OPENOCD_INTERFACE) \
	  --target $(OPENOCD_TARGET) $(if $(FLASH_SERIAL),--serial $(FLASH_SERIAL)) \
	  $(if $(CONFIG),--config="$(CONFIG)")
