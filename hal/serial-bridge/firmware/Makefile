# prctl serial bridge firmware: ATmega328P at 16 MHz (Arduino Uno / Nano).
#
#   make                 build/serial-bridge.elf and build/serial-bridge.hex
#   make size            flash and RAM use, and the margin left (avr-size)
#   make host-test       build protocol.c + device.c for this PC with $(HOSTCC), self-test
#   make flash           program the board with avrdude (not run by any test):
#                          Uno, through its bootloader:   make flash PORT=/dev/ttyACM0
#                          Nano (old bootloader):         make flash PORT=/dev/ttyUSB0 AVRDUDE_BAUD=57600
#                          ISP programmer, no bootloader: make flash PROGRAMMER=usbasp PORT=usb
#   make BAUD=115200     fallback for a USB bridge that cannot do 1 Mbaud (see ../PROTOCOL.md)
#
# Toolchain (Debian): apt-get install gcc-avr avr-libc binutils-avr; avrdude for flash.

MCU          ?= atmega328p
F_CPU        ?= 16000000UL
BAUD         ?= 1000000UL
BUILD        ?= build
HOST_BUILD   ?= $(BUILD)/host

AVR_CC       ?= avr-gcc
AVR_OBJCOPY  ?= avr-objcopy
AVR_SIZE     ?= avr-size
HOSTCC       ?= cc

PROGRAMMER   ?= arduino
PORT         ?= /dev/ttyACM0
AVRDUDE_BAUD ?= 115200
AVRDUDE      ?= avrdude

WARN         := -Wall -Wextra -Werror
AVR_CFLAGS   := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -DBAUD=$(BAUD) -Os -std=gnu99 $(WARN) \
                -ffunction-sections -fdata-sections -MMD -MP
AVR_LDFLAGS  := -mmcu=$(MCU) -Wl,--gc-sections
# make PROTOCOL=2: version 2, device pacing (../PROTOCOL.md); the host accepts only 1 yet.
ifdef PROTOCOL
AVR_CFLAGS   += -DPROTO_VERSION=$(PROTOCOL)u
endif
ifdef DEVICE_ID
AVR_CFLAGS   += -DDEVICE_ID='"$(DEVICE_ID)"'
endif
# The host build must not see F_CPU, BAUD or DEVICE_ID: the tests compare it with the
# document's examples, which use the defaults.
HOST_CFLAGS  := -std=c99 -pedantic -O2 $(WARN)

FW_SRC       := main.c protocol.c device.c
FW_OBJ       := $(FW_SRC:%.c=$(BUILD)/%.o)
ELF          := $(BUILD)/serial-bridge.elf
HEX          := $(BUILD)/serial-bridge.hex
HOST_BIN     := $(HOST_BUILD)/host_test
HOST_SRC     := host_test.c protocol.c device.c

.PHONY: all size flash host-test host-build clean

all: $(ELF) $(HEX)

$(BUILD)/%.o: %.c | $(BUILD)
	$(AVR_CC) $(AVR_CFLAGS) -c -o $@ $<

$(ELF): $(FW_OBJ)
	$(AVR_CC) $(AVR_LDFLAGS) -o $@ $^

$(HEX): $(ELF)
	$(AVR_OBJCOPY) -O ihex -R .eeprom $< $@

$(BUILD):
	mkdir -p $@

# The ATmega328P's 32 KiB of flash less the Uno's 512-byte bootloader, and its 2 KiB of
# RAM, of which what the static data leaves is the stack's.
FLASH_BYTES  ?= 32256
RAM_BYTES    ?= 2048

size: $(ELF)
	@$(AVR_SIZE) -A $(ELF) | awk -v flash=$(FLASH_BYTES) -v ram=$(RAM_BYTES) ' \
	    $$1 == ".text" || $$1 == ".data" { f += $$2 } \
	    $$1 == ".data" || $$1 == ".bss" || $$1 == ".noinit" { r += $$2 } \
	    END { printf "flash %d of %d bytes, %d left (%.0f %%)\n", f, flash, flash - f, 100 * (flash - f) / flash; \
	          printf "RAM %d of %d bytes static, %d left for the stack (%.0f %%)\n", r, ram, ram - r, 100 * (ram - r) / ram }'

flash: $(HEX)
	$(AVRDUDE) -p m328p -c $(PROGRAMMER) -P $(PORT) -b $(AVRDUDE_BAUD) -U flash:w:$(HEX):i

host-build: $(HOST_BIN)

$(HOST_BIN): $(HOST_SRC) protocol.h device.h
	mkdir -p $(HOST_BUILD)
	$(HOSTCC) $(HOST_CFLAGS) -o $@ $(HOST_SRC)

host-test: $(HOST_BIN)
	$(HOST_BIN) selftest

clean:
	rm -rf $(BUILD)

-include $(FW_OBJ:.o=.d)
