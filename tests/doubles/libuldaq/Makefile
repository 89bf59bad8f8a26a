# Builds the fake libuldaq; see README.md.
#   make        -> libuldaq.so (+ the libuldaq.so.1 link)
#   make check  -> also diff its ul* exports against what the uldaq wrapper uses
#   make clean

HERE := $(dir $(abspath $(lastword $(MAKEFILE_LIST))))
# The project venv has the real uldaq package; fall back to any python3.
PYTHON ?= $(firstword $(wildcard $(HERE)../../../.venv/bin/python) python3)

CC = cc
CFLAGS = -std=c99 -O2 -fPIC -Wall -Wextra -Werror -pthread
LDFLAGS = -shared -Wl,-soname,libuldaq.so.1
LDLIBS = -ldl -lm

all: libuldaq.so libuldaq.so.1

# One compiler run over all the files: the library is small, and no objects
# are left behind to go stale.
SRCS = fake_uldaq.c config.c tables.c device.c analog_in.c analog_out.c scan.c scan_ao.c \
	scan_ai.c plant.c stubs.c

libuldaq.so: $(SRCS) fake_uldaq.h Makefile
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $(SRCS) $(LDLIBS)

# ctypes.util.find_library('uldaq') answers with a SONAME, and a real libuldaq
# installed system-wide is found as libuldaq.so.1: this name in the
# LD_LIBRARY_PATH directory makes the fake win over it.
libuldaq.so.1: libuldaq.so
	ln -sf libuldaq.so $@

check: all
	sh ./check_symbols.sh "$(PYTHON)" libuldaq.so

clean:
	rm -f libuldaq.so libuldaq.so.1

.PHONY: all check clean
