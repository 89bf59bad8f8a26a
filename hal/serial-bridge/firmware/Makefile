# prctl serial bridge firmware: ATmega328P at 16 MHz (Arduino Uno / Nano).
#
#   make                 build/serial-bridge.elf and build/serial-bridge.hex
#   make size            flash and RAM use (avr-size)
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

size: $(ELF)
	$(AVR_SIZE) --format=avr --mcu=$(MCU) $(ELF)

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
