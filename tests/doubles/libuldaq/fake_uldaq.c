/*
 * fake_uldaq.c - a test double for MCC's libuldaq (Universal Library for Linux).
 *
 * The Python `uldaq` package is a ctypes wrapper around libuldaq.so.  Built as
 * libuldaq.so and put first on LD_LIBRARY_PATH, the fake lets the real wrapper
 * run without hardware:
 *   - it simulates one or more USB-1608GX-2AO-like devices;
 *   - ulAIn returns scripted volts, or a plant's (FAKE_ULDAQ_PLANT); ulAOut /
 *     ulAOutArray are validated like the real library does it and recorded in
 *     a log file;
 *   - the paced scans (ulAOutScan, ulAInScan) run on the monotonic clock,
 *     computed lazily inside each call (scan.c);
 *   - FAKE_ULDAQ_FAIL makes chosen calls fail with chosen UL error codes.
 *
 * Configuration comes from FAKE_ULDAQ_* environment variables, read on the
 * first call (README.md lists them).  A bad setting stops the process with a
 * message: a double that silently ignores a typo gives green tests that test
 * nothing.
 *
 * Argument checks and their order follow the real library (ulc.cpp,
 * AiDevice.cpp, AoDevice.cpp in github.com/mccdaq/uldaq), so a test sees the
 * error codes a real device gives.  The functions of subsystems the simulated
 * device lacks (triggers, queues, DIO, counters, timers, events, memory,
 * configuration) answer ERR_BAD_DEV_TYPE, as the real library does for such a
 * device.
 * Every symbol the wrapper resolves is exported: `make check` verifies it.
 *
 * This file holds the simulated state and the plumbing of every entry point
 * (locking, handles, FAKE_ULDAQ_FAIL, the log); fake_uldaq.h lists the other
 * files, by concern.
 */
#include <stdarg.h>
#include <string.h>

#include "fake_uldaq.h"

/* ctypes releases the GIL around foreign calls, so a multi-threaded caller
 * really calls in parallel: one lock serialises every entry point. */
pthread_mutex_t mutex = PTHREAD_MUTEX_INITIALIZER;
int initialized;

char product[FIELD];
unsigned int product_id;
int num_devices, ai_chans, ao_chans, num_ai_ranges, num_ao_ranges;
int ai_pacer = 1, ao_pacer = 1;
long ai_burst = 128;
int num_rows, num_rules;
struct device devices[MAX_DEVICES];
int ai_ranges[MAX_RANGES], ao_ranges[MAX_RANGES];
struct row ai_default, *ai_rows;
struct rule rules[MAX_RULES];
struct handle handles[MAX_HANDLES];
DaqDeviceHandle next_handle = 1; /* never reused, like the real library */
FILE *log_file;

/* ---- Plumbing shared by the entry points ---- */

void lock(void)
{
	pthread_mutex_lock(&mutex);
	if (!initialized)
		init();
}

int unlock(int rc)
{
	pthread_mutex_unlock(&mutex);
	return rc;
}

static struct handle *find_handle(DaqDeviceHandle h)
{
	int i;

	for (i = 0; h && i < MAX_HANDLES; i++)
		if (handles[i].id == h)
			return &handles[i];
	return NULL;
}

/* Counts this call for FAKE_ULDAQ_FAIL; returns the error to inject, or 0.
 * serial is the device called (NULL for calls not aimed at one). */
int injected(const char *func, const char *serial)
{
	int i, rc = 0;

	for (i = 0; i < num_rules; i++) {
		struct rule *r = &rules[i];

		if (strcmp(r->func, func) || (*r->serial && (!serial || strcmp(r->serial, serial))))
			continue;
		r->calls++;
		if (!rc && (r->once ? r->calls == r->nth : r->calls >= r->nth))
			rc = r->code;
	}
	return rc;
}

/* Start of every call on a device handle: lock, look the handle up, apply
 * FAKE_ULDAQ_FAIL.  Returns the error to answer with, or 0 to go on. */
int begin(const char *func, DaqDeviceHandle h, struct handle **hd)
{
	int rc;

	lock();
	*hd = find_handle(h);
	if (*hd && (*hd)->dev) /* time has passed for the device's scans since the last call */
		catch_up((*hd)->dev, now_s());
	rc = injected(func, *hd ? (*hd)->desc.uniqueId : NULL);
	return rc ? rc : *hd ? 0 : ERR_BAD_DEV_HANDLE;
}

const char *serial_of(const struct handle *hd)
{
	return hd ? hd->desc.uniqueId : "-";
}

int in_list(int code, const int *list, int n)
{
	while (n--)
		if (list[n] == code)
			return 1;
	return 0;
}

/* snprintf that appends at len and never overruns, even once truncated. */
size_t append(char *buf, size_t size, size_t len, const char *fmt, ...)
{
	va_list ap;
	int n;

	if (len >= size)
		return len;
	va_start(ap, fmt);
	n = vsnprintf(buf + len, size - len, fmt, ap);
	va_end(ap);
	return n < 0 ? len : len + (size_t)n;
}

/* One line per call, flushed at once so the test reads the exact exchange even
 * if the process is still running or was killed. */
void log_line(const char *fmt, ...)
{
	va_list ap;

	if (!log_file)
		return;
	va_start(ap, fmt);
	vfprintf(log_file, fmt, ap);
	va_end(ap);
	fputc('\n', log_file);
	fflush(log_file);
}
