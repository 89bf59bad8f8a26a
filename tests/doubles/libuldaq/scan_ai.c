/*
 * scan_ai.c - the paced A/D of a USB-1608GX-2AO: ulAInScan, its status, wait
 * and stop, and ulAIGetInfoDbl.  The checks and their order are those of
 * AiDevice::check_AInScan_Args.  Scan k is sampled at t0 + k / rate (every
 * channel of it at once), from the script or the plant like ulAIn, and
 * computed lazily (scan.c).
 *
 * The samples reach the caller's buffer, and the status counts, in USB-packet
 * bursts: FAKE_ULDAQ_AI_BURST samples at a time (default 128, as the real
 * library's counts step at these rates, mccdaq/uldaq#57 and #58); the rest of
 * a finite scan comes with its last sample, and the scan is then IDLE at once
 * (UsbScanTransferIn ends it on that transfer).  Stopping drops the samples of
 * the burst still being filled.
 */
#include <math.h>
#include <stdlib.h>

#include "fake_uldaq.h"

#define AI_SIMULATED (SO_SINGLEIO | SO_BLOCKIO | SO_CONTINUOUS)
#define AI_OPTIONS (AI_SIMULATED | SO_EXTCLOCK | SO_EXTTRIGGER | SO_RETRIGGER | SO_BURSTMODE)

double ai_done_at(const struct scan *sc)
{
	return sc->continuous ? INFINITY : sc->t0 + (double)(sc->n - 1) / sc->rate;
}

/* The A/D's volts for scans [from, to), channel after channel. */
static double *take(struct device *dev, const struct scan *sc, long long from, long long to)
{
	long long k, count = to - from;
	double *v = malloc((size_t)(count * sc->chans) * sizeof *v);
	int i;

	if (!v)
		die("out of memory");
	if (plant_on)
		plant_ai_scan(dev->serial, sc->t0 + (double)from / sc->rate, 1.0 / sc->rate, count,
			      sc->lo, sc->hi, v);
	else
		for (k = 0; k < count; k++)
			for (i = 0; i < sc->chans; i++)
				v[k * sc->chans + i] = scripted_ai(dev, sc->lo + i);
	for (i = 0; i < count * sc->chans; i++)
		v[i] = ai_sample(sc->range, sc->flags, v[i]);
	return v;
}

/* Samples go to the caller's buffer once their burst is complete; until then
 * they wait in sc->copy (a ring of one burst). */
void ai_catch_up(struct device *dev, double now)
{
	struct scan *sc = &dev->ai_scan;
	long long k = 0, i, acquired, old, deliver, buffer = 0;
	double *v;

	if (!sc->running || (acquired = scans_by(sc, now)) == sc->done)
		return;
	buffer = sc->n * sc->chans;
	old = sc->done * sc->chans;
	deliver = !sc->continuous && acquired == sc->n ? buffer
		: acquired * sc->chans / ai_burst * ai_burst;
	for (i = sc->total; i < old && i < deliver; i++)
		sc->data[i % buffer] = sc->copy[i % sc->copy_size];
	v = take(dev, sc, sc->done, acquired);
	for (i = old; i < acquired * sc->chans; i++, k++)
		if (i < deliver)
			sc->data[i % buffer] = v[k];
		else
			sc->copy[i % sc->copy_size] = v[k];
	free(v);
	sc->done = acquired;
	if (deliver > sc->total)
		sc->total = deliver;
	if (!sc->continuous && acquired == sc->n) {
		sc->running = 0;
		log_line("aiscan-end %s %lld %.6f", dev->serial, sc->n, ai_done_at(sc));
	}
}

void ai_stop(struct device *dev, double now)
{
	struct scan *sc = &dev->ai_scan;

	if (!sc->running)
		return;
	sc->running = 0;
	log_line("aiscan-stop %s %lld %.6f %lld", dev->serial, sc->done, now, sc->total);
}

/* ulc.cpp, then AiDevice::check_AInScan_Args in its order; NaN rates are
 * refused too.  Last, what the double does not simulate. */
static int check_scan(const struct handle *hd, int lo, int hi, int mode, int range, int n,
		      const double *rate, unsigned int options, unsigned int flags,
		      const double *data)
{
	int chans = mode == AI_SINGLE_ENDED ? ai_chans : mode == AI_DIFFERENTIAL ? ai_chans / 2 : 0;
	unsigned int io = options & (SO_SINGLEIO | SO_BLOCKIO | SO_BURSTIO);

	if (!ai_chans)
		return ERR_BAD_DEV_TYPE;
	if (!rate)
		return ERR_BAD_ARG;
	if (!ai_pacer)
		return ERR_BAD_DEV_TYPE;
	if (hd->dev && hd->dev->ai_scan.running)
		return ERR_ALREADY_ACTIVE;
	if (io & (io - 1)) /* more than one of SINGLEIO, BLOCKIO, BURSTIO */
		return ERR_BAD_OPTION;
	if (mode != AI_SINGLE_ENDED && mode != AI_DIFFERENTIAL)
		return ERR_BAD_INPUT_MODE;
	if (lo < 0 || hi < 0 || lo >= chans || hi >= chans || lo > hi)
		return ERR_BAD_AI_CHAN;
	if (!in_list(range, ai_ranges, num_ai_ranges))
		return ERR_BAD_RANGE;
	if (!data)
		return ERR_BAD_BUFFER;
	if (options & ~(unsigned int)AI_OPTIONS)
		return ERR_BAD_OPTION;
	if (flags & ~(unsigned int)(NOSCALEDATA | NOCALIBRATEDATA))
		return ERR_BAD_FLAG;
	if (!(options & SO_EXTCLOCK) && (*rate > MAX_AI_RATE || *rate * (hi - lo + 1) > MAX_AI_RATE))
		return ERR_BAD_RATE;
	if (*rate <= 0.0 || isnan(*rate))
		return ERR_BAD_RATE;
	if (n < 1)
		return ERR_BAD_SAMPLE_COUNT;
	if (!hd->connected)
		return ERR_NO_CONNECTION_ESTABLISHED;
	return options & ~(unsigned int)AI_SIMULATED ? ERR_BAD_OPTION : 0;
}

int ulAInScan(DaqDeviceHandle h, int lowChan, int highChan, int inputMode, int range,
	      int samplesPerChan, double *rate, unsigned int options, unsigned int flags,
	      double *data)
{
	struct handle *hd;
	char mbuf[16], rbuf[16], asked[32] = "-", set[64] = "";
	int rc = begin("ulAInScan", h, &hd);

	if (!rc)
		rc = check_scan(hd, lowChan, highChan, inputMode, range, samplesPerChan, rate,
				options, flags, data);
	if (rate)
		snprintf(asked, sizeof asked, "%.6f", *rate);
	if (!rc) {
		struct scan *sc = &hd->dev->ai_scan;

		free(sc->copy);
		sc->lo = lowChan, sc->hi = highChan, sc->chans = highChan - lowChan + 1;
		sc->mode = inputMode, sc->range = range, sc->n = samplesPerChan;
		sc->options = options, sc->flags = flags;
		sc->continuous = !!(options & SO_CONTINUOUS);
		sc->rate = pacer_rate(*rate, options), sc->t0 = now_s(), sc->data = data;
		sc->copy_size = ai_burst;
		if (!(sc->copy = malloc((size_t)sc->copy_size * sizeof *sc->copy)))
			die("out of memory");
		sc->done = sc->total = 0, sc->running = 1;
		*rate = sc->rate;
		snprintf(set, sizeof set, " %.6f %.6f", sc->rate, sc->t0);
	}
	log_line("ulAInScan %s %d %d %s %s %d %s %u %u -> %d%s", serial_of(hd), lowChan, highChan,
		 mode_name(inputMode, mbuf), range_name(range, rbuf), samplesPerChan, asked,
		 options, flags, rc, set);
	if (!rc)
		ai_catch_up(hd->dev, hd->dev->ai_scan.t0); /* scan 0 is sampled at once */
	return unlock(rc);
}

int ulAInScanStatus(DaqDeviceHandle h, int *status, TransferStatus *xfer)
{
	return scan_status("ulAInScanStatus", h, 0, status, xfer);
}

int ulAInScanWait(DaqDeviceHandle h, unsigned int waitType, long long waitParam, double timeout)
{
	(void)waitParam;
	return wait_scan("ulAInScanWait", h, 0, waitType, timeout);
}

int ulAInScanStop(DaqDeviceHandle h)
{
	return scan_stop("ulAInScanStop", h, 0);
}

int ulAIGetInfoDbl(DaqDeviceHandle h, unsigned int item, unsigned int index, double *value)
{
	(void)index;
	return info_dbl("ulAIGetInfoDbl", h, 0, item, value);
}
