/*
 * scan.c - what the paced scans (scan_ao.c, scan_ai.c) share: the monotonic
 * clock, the pacer's rate, the status counts and the wait.
 *
 * There is no thread here: a background thread calling into Python (the plant)
 * while the caller holds the GIL and waits for this library's lock would
 * deadlock.  Instead every entry point first brings the device's scans up to
 * the clock's now (catch_up, from begin()), so what a scan did between two
 * calls is computed at the second one, from the sample times t0 + k / rate.
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, nanosleep */

#include <limits.h>
#include <math.h>
#include <time.h>

#include "fake_uldaq.h"

double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* IoDevice::calcPacerPeriod: the pacer divides its clock by a whole number, so
 * the rate set is clock / (floor(clock / rate - 1) + 1); an external clock is
 * taken at its word. */
double pacer_rate(double rate, unsigned int options)
{
	double period;

	if (options & SO_EXTCLOCK)
		return rate;
	period = CLOCK_HZ / rate;
	if (period > 0)
		--period;
	if (period > UINT_MAX)
		period = UINT_MAX;
	return CLOCK_HZ / (1.0 + (double)(unsigned int)period);
}

/* Scans whose time has come by now (finite: at most n). */
long long scans_by(const struct scan *sc, double now)
{
	long long k = now < sc->t0 ? 0 : (long long)floor((now - sc->t0) * sc->rate) + 1;

	return !sc->continuous && k > sc->n ? sc->n : k;
}

void catch_up(struct device *dev, double now)
{
	ao_catch_up(dev, now); /* the D/A first: the A/D may read it back */
	ai_catch_up(dev, now);
}

void stop_scans(struct device *dev, double now)
{
	catch_up(dev, now);
	ao_stop(dev, now);
	ai_stop(dev, now);
}

/* IoDevice::getXferStatus: counts of samples handed over (AO) or received (AI);
 * the index is that of the last whole scan in the buffer, -1 before the first. */
void fill_status(const struct scan *sc, int *status, TransferStatus *xfer)
{
	unsigned long long total = (unsigned long long)sc->total, chans = (unsigned long long)sc->chans;

	*status = sc->running ? SS_RUNNING : SS_IDLE;
	xfer->currentTotalCount = total;
	xfer->currentScanCount = chans && total >= chans ? total / chans : 0;
	xfer->currentIndex = -1;
	if (chans && total >= chans)
		xfer->currentIndex = (long long)((total - total % chans - chans) %
						 ((unsigned long long)sc->n * chans));
}

/* Whether the subsystem (AO or AI) can scan at all: else BAD_DEV_TYPE. */
static int paced(int ao)
{
	return ao ? ao_chans && ao_pacer : ai_chans && ai_pacer;
}

static struct scan *scan_of(struct device *dev, int ao)
{
	return ao ? &dev->ao_scan : &dev->ai_scan;
}

/* ulAOutScanStatus, ulAInScanStatus (AoUsbBase / AiUsbBase::getStatus). */
int scan_status(const char *func, DaqDeviceHandle h, int ao, int *status, TransferStatus *xfer)
{
	static const struct scan never;
	struct handle *hd;
	int rc = begin(func, h, &hd);

	if (!rc && !paced(ao))
		rc = ERR_BAD_DEV_TYPE;
	if (!rc && (!status || !xfer))
		rc = ERR_BAD_ARG;
	if (!rc)
		fill_status(hd->dev ? scan_of(hd->dev, ao) : &never, status, xfer);
	return unlock(rc);
}

/* ulAOutScanStop, ulAInScanStop: stopping an idle scan is no error. */
int scan_stop(const char *func, DaqDeviceHandle h, int ao)
{
	struct handle *hd;
	int rc = begin(func, h, &hd);

	if (!rc && !paced(ao))
		rc = ERR_BAD_DEV_TYPE;
	if (!rc && hd->dev)
		(ao ? ao_stop : ai_stop)(hd->dev, now_s());
	log_line("%s %s -> %d", func, serial_of(hd), rc);
	return unlock(rc);
}

/* ulc.cpp's ulAOGetInfoDbl, ulAIGetInfoDbl; a subsystem without a pacer reports no
 * rates.  The burst items are the AI's only. */
int info_dbl(const char *func, DaqDeviceHandle h, int ao, unsigned int item, double *value)
{
	struct handle *hd;
	int rc = begin(func, h, &hd), pacer = ao ? ao_pacer : ai_pacer;

	if (!rc && !value)
		rc = ERR_BAD_ARG;
	if (!rc && !(ao ? ao_chans : ai_chans))
		rc = ERR_BAD_DEV_TYPE;
	if (!rc) {
		switch (item) {
		case INFO_MIN_SCAN_RATE: *value = pacer ? MIN_SCAN_RATE : 0; break;
		case INFO_MAX_SCAN_RATE: *value = !pacer ? 0 : ao ? MAX_AO_RATE : MAX_AI_RATE; break;
		case INFO_MAX_THROUGHPUT:
			*value = !pacer ? 0 : ao ? MAX_AO_RATE * ao_chans : MAX_AI_RATE;
			break;
		case INFO_MAX_BURST_RATE: case INFO_MAX_BURST_THROUGHPUT:
			if (ao)
				rc = ERR_BAD_INFO_ITEM;
			else
				*value = 0;
			break;
		default: rc = ERR_BAD_INFO_ITEM;
		}
	}
	return unlock(rc);
}

/* IoDevice::waitUntilDone: WAIT_UNTIL_DONE with a timeout > 0 waits up to that
 * long (ERR_TIMEDOUT if the scan still runs), -1 for ever; any other type or
 * timeout returns at once.  The lock is let go while sleeping, so another
 * thread may stop the scan meanwhile. */
int wait_scan(const char *func, DaqDeviceHandle h, int ao, unsigned int type, double timeout)
{
	struct handle *hd;
	struct scan *sc;
	double now, deadline, wake;
	int rc = begin(func, h, &hd);

	if (!rc && !paced(ao))
		rc = ERR_BAD_DEV_TYPE;
	sc = !rc && hd->dev ? scan_of(hd->dev, ao) : NULL;
	if (sc && sc->running && type == WAIT_UNTIL_DONE && (timeout > 0 || timeout == -1)) {
		now = now_s();
		deadline = timeout > 0 ? now + timeout : INFINITY;
		while (sc->running && !rc) {
			wake = fmin(fmin(ao ? ao_done_at(sc) : ai_done_at(sc), deadline), now + 0.02);
			pthread_mutex_unlock(&mutex);
			if (wake > now) {
				struct timespec ts;
				double s = wake - now;

				ts.tv_sec = (time_t)s;
				ts.tv_nsec = (long)((s - (double)ts.tv_sec) * 1e9);
				nanosleep(&ts, NULL);
			}
			pthread_mutex_lock(&mutex);
			now = now_s();
			catch_up(hd->dev, now);
			if (sc->running && now >= deadline)
				rc = ERR_TIMEDOUT;
		}
	}
	log_line("%s %s %u %.6f -> %d", func, serial_of(hd), type, timeout, rc);
	return unlock(rc);
}

/* "v0,v1,...", volts %.6f as everywhere in the log. */
const char *volts_list(char *buf, size_t size, const double *v, int n)
{
	size_t len = 0;
	int i;

	buf[0] = '\0';
	for (i = 0; i < n; i++)
		len = append(buf, size, len, "%s%.6f", i ? "," : "", v[i]);
	return buf;
}
