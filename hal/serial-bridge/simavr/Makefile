# The serial bridge's firmware on a simulated ATmega328P (simavr): README.md.
#
#   make            build/serial-bridge-sim, the simulated board, and the firmware it runs
#                   (../firmware/build/serial-bridge.elf)
#   make program    the simulated board alone
#   make bench      build/bench.elf: the firmware's portable code between cycle marks
#
# Debian: apt-get install simavr libsimavr-dev libelf-dev (and gcc-avr avr-libc for the
# firmware). Only libsimavr: its parts library wants OpenGL, and its uart_pty is not used.

BUILD       ?= build
FIRMWARE    ?= ../firmware
CC          ?= cc
PKG_CONFIG  ?= pkg-config

SIMAVR_CFLAGS := $(shell $(PKG_CONFIG) --cflags simavr 2>/dev/null || echo -I/usr/include/simavr)
SIMAVR_LIBS   := $(shell $(PKG_CONFIG) --libs simavr 2>/dev/null || echo -lsimavr) -lelf -lutil
CFLAGS        := -std=gnu99 -O2 -Wall -Wextra -Werror $(SIMAVR_CFLAGS)

BIN := $(BUILD)/serial-bridge-sim
SRC := board.c mcp4922.c

.PHONY: all program firmware bench clean

all: program firmware

program: $(BIN)

$(BIN): $(SRC) mcp4922.h | $(BUILD)
	$(CC) $(CFLAGS) -o $@ $(SRC) $(SIMAVR_LIBS)

AVR_CC      ?= avr-gcc
# As the firmware's Makefile builds it.
AVR_CFLAGS  := -mmcu=atmega328p -DF_CPU=16000000UL -Os -std=gnu99 -Wall -Wextra -Werror \
               -ffunction-sections -fdata-sections -Wl,--gc-sections -I$(FIRMWARE)
BENCH       := $(BUILD)/bench.elf

bench: $(BENCH)

$(BENCH): bench.c $(FIRMWARE)/protocol.c $(FIRMWARE)/device.c $(wildcard $(FIRMWARE)/*.h) | $(BUILD)
	$(AVR_CC) $(AVR_CFLAGS) -o $@ bench.c $(FIRMWARE)/protocol.c $(FIRMWARE)/device.c

firmware:
	$(MAKE) -s -C $(FIRMWARE) all

$(BUILD):
	mkdir -p $@

clean:
	rm -rf $(BUILD)
