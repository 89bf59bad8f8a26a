/*
 * scan_ao.c - the paced D/A of a USB-1608GX-2AO: ulAOutScan, its status, wait
 * and stop, and ulAOGetInfoDbl.  The checks and their order are those of
 * AoDevice::check_AOutScan_Args; the timing is what AoUsb1208hs (which
 * AoUsb1608g extends), AoUsbBase and UsbScanTransferOut do, computed lazily
 * (scan.c): sample k goes out at t0 + k / rate and the D/A holds it until the
 * next one, and after the last one, for good.
 *
 * What the status counts is what the library has handed to USB transfers, not
 * what the D/A has put out: at the start 32 transfers are queued and the
 * device takes them into its 4 KiB FIFO, so the count runs ahead of the output
 * by 32 transfers plus the FIFO (1056 scans of two channels at 100 Hz).  The
 * library notices the end late: its transfer thread asks the device 250 ms
 * after the last transfer completed, then every 100 ms; until then the status
 * says RUNNING and a_out / a_out_list are refused with ALREADY_ACTIVE.
 */
#include <math.h>
#include <stdlib.h>

#include "fake_uldaq.h"

#define XFER_COUNT 32                /* UsbScanTransferOut::MAX_XFER_COUNT */
#define MAX_STAGE_BYTES 16384        /* UsbScanTransferOut::MAX_STAGE_SIZE */
#define PACKET_BYTES 512             /* the bulk endpoint's packet */
#define STAGE_S 0.010                /* UsbScanTransferOut's STAGE_RATE */
#define FIRST_CHECK_S 0.25           /* the transfer thread's first timeout */
#define CHECK_S 0.10                 /* and the later ones */
#define AO_SIMULATED (SO_SINGLEIO | SO_BLOCKIO | SO_CONTINUOUS)
#define AO_OPTIONS (AO_SIMULATED | SO_EXTCLOCK | SO_EXTTRIGGER | SO_RETRIGGER)

/* Samples handed over beyond those put out: the queued transfers (AoUsbBase::
 * calcStageSize: one scan each in SINGLEIO, which is the default up to
 * 1000 Hz, else 10 ms of samples in whole packets) and the device's FIFO. */
static long long ahead(const struct scan *sc)
{
	long long buffer_bytes = sc->n * sc->chans * 2, stage;

	if ((sc->options & SO_SINGLEIO) || (!(sc->options & SO_BLOCKIO) && sc->rate <= 1000.0)) {
		stage = sc->chans * 2;
	} else {
		stage = (long long)(sc->chans * sc->rate * 2 * STAGE_S);
		if (stage % PACKET_BYTES)
			stage += PACKET_BYTES - stage % PACKET_BYTES;
		if (stage > buffer_bytes)
			stage = buffer_bytes - buffer_bytes % PACKET_BYTES;
		if (stage < PACKET_BYTES)
			stage = PACKET_BYTES;
		if (stage > MAX_STAGE_BYTES)
			stage = MAX_STAGE_BYTES;
	}
	return (XFER_COUNT * stage + AO_FIFO_BYTES) / 2;
}

/* When the library will notice that a finite scan has ended (see the top). */
static double noticed_at(const struct scan *sc)
{
	long long rest = sc->n * sc->chans - ahead(sc), last_xfer_scan = 1;
	double t_done = sc->t0 + (double)sc->n / sc->rate, t;

	if (rest > 0)
		last_xfer_scan = (rest + sc->chans - 1) / sc->chans;
	t = sc->t0 + (double)(last_xfer_scan - 1) / sc->rate + FIRST_CHECK_S;
	if (t < t_done)
		t += ceil((t_done - t) / CHECK_S - 1e-9) * CHECK_S;
	return t;
}

double ao_done_at(const struct scan *sc)
{
	return sc->continuous ? INFINITY : sc->t_noticed;
}

static const double *sample_volts(const struct scan *sc, long long k)
{
	return &sc->copy[(k % sc->n) * sc->chans];
}

void ao_catch_up(struct device *dev, double now)
{
	struct scan *sc = &dev->ao_scan;
	long long k, p, handed;
	int logged = 0;
	char vs[MAX_CHANS * 16];

	if (!sc->running)
		return;
	p = scans_by(sc, now);
	for (k = sc->done; k < p; k++) {
		log_line("aoscan-played %s %lld %.6f %s", dev->serial, k, sc->t0 + (double)k / sc->rate,
			 volts_list(vs, sizeof vs, sample_volts(sc, k), sc->chans));
		logged = 1;
	}
	if (p > sc->done) {
		const double *v = sample_volts(sc, p - 1);
		int i;

		for (i = 0; i < sc->chans; i++)
			dev->dac[sc->lo + i] = v[i];
		sc->done = p;
	}
	handed = p * sc->chans + ahead(sc);
	sc->total = !sc->continuous && handed > sc->n * sc->chans ? sc->n * sc->chans : handed;
	if (!sc->continuous && !sc->ended && now >= sc->t0 + (double)sc->n / sc->rate) {
		sc->ended = logged = 1;
		log_line("aoscan-end %s %lld %.6f %s", dev->serial, sc->n,
			 sc->t0 + (double)sc->n / sc->rate,
			 volts_list(vs, sizeof vs, &dev->dac[sc->lo], sc->chans));
	}
	if (!sc->continuous && now >= sc->t_noticed)
		sc->running = 0;
	if (logged && plant_on)
		plant_sync(dev->serial, now);
}

void ao_stop(struct device *dev, double now)
{
	struct scan *sc = &dev->ao_scan;
	char vs[MAX_CHANS * 16];

	if (!sc->running)
		return;
	sc->running = 0;
	log_line("aoscan-stop %s %lld %.6f %s", dev->serial, sc->done, now,
		 volts_list(vs, sizeof vs, &dev->dac[sc->lo], sc->chans));
	if (plant_on)
		plant_ao_stop(dev->serial, now);
}

/* ulc.cpp, then AoDevice::check_AOutScan_Args in its order; NaN rates are
 * refused too.  Last, what the double does not simulate: an external clock or
 * trigger would have to come from somewhere. */
static int check_scan(const struct handle *hd, int lo, int hi, int range, int n,
		      const double *rate, unsigned int options, unsigned int flags,
		      const double *data)
{
	if (!ao_chans)
		return ERR_BAD_DEV_TYPE;
	if (!rate)
		return ERR_BAD_ARG;
	if (!ao_pacer)
		return ERR_BAD_DEV_TYPE;
	if (hd->dev && hd->dev->ao_scan.running)
		return ERR_ALREADY_ACTIVE;
	if ((options & SO_SINGLEIO) && (options & SO_BLOCKIO))
		return ERR_BAD_OPTION;
	if (lo < 0 || hi < 0 || lo > ao_chans || hi >= ao_chans || lo > hi)
		return ERR_BAD_AO_CHAN;
	if (!in_list(range, ao_ranges, num_ao_ranges))
		return ERR_BAD_RANGE;
	if (options & ~(unsigned int)AO_OPTIONS)
		return ERR_BAD_OPTION;
	if (flags & ~(unsigned int)(NOSCALEDATA | NOCALIBRATEDATA))
		return ERR_BAD_FLAG;
	if (!data)
		return ERR_BAD_BUFFER;
	if (!(options & SO_EXTCLOCK) &&
	    (*rate > MAX_AO_RATE || *rate * (hi - lo + 1) > MAX_AO_RATE * ao_chans))
		return ERR_BAD_RATE;
	if (*rate <= 0.0 || isnan(*rate))
		return ERR_BAD_RATE;
	if (n < 1)
		return ERR_BAD_SAMPLE_COUNT;
	if (!hd->connected)
		return ERR_NO_CONNECTION_ESTABLISHED;
	return options & ~(unsigned int)AO_SIMULATED ? ERR_BAD_OPTION : 0;
}

/* The scan starts now with sample 0; the table is converted to D/A volts at
 * once (the real library converts each sample as it hands it over). */
static void start(struct device *dev, int lo, int hi, int range, int n, double rate,
		  unsigned int options, unsigned int flags, double *data)
{
	struct scan *sc = &dev->ao_scan;
	long long i;

	free(sc->copy);
	sc->lo = lo, sc->hi = hi, sc->chans = hi - lo + 1, sc->range = range, sc->n = n;
	sc->options = options, sc->flags = flags, sc->continuous = !!(options & SO_CONTINUOUS);
	sc->rate = pacer_rate(rate, options), sc->t0 = now_s(), sc->data = data;
	sc->copy_size = sc->n * sc->chans;
	if (!(sc->copy = malloc((size_t)sc->copy_size * sizeof *sc->copy)))
		die("out of memory");
	for (i = 0; i < sc->copy_size; i++)
		sc->copy[i] = dac_volts(range, flags, data[i]);
	sc->done = sc->total = 0, sc->ended = 0, sc->running = 1;
	sc->t_noticed = noticed_at(sc);
}

int ulAOutScan(DaqDeviceHandle h, int lowChan, int highChan, int range, int samplesPerChan,
	       double *rate, unsigned int options, unsigned int flags, double *data)
{
	struct handle *hd;
	char rbuf[16], asked[32] = "-", set[64] = "";
	int rc = begin("ulAOutScan", h, &hd);

	if (!rc)
		rc = check_scan(hd, lowChan, highChan, range, samplesPerChan, rate, options, flags,
				data);
	if (rate)
		snprintf(asked, sizeof asked, "%.6f", *rate);
	if (!rc) {
		struct scan *sc = &hd->dev->ao_scan;

		start(hd->dev, lowChan, highChan, range, samplesPerChan, *rate, options, flags, data);
		*rate = sc->rate;
		snprintf(set, sizeof set, " %.6f %.6f", sc->rate, sc->t0);
	}
	log_line("ulAOutScan %s %d %d %s %d %s %u %u -> %d%s", serial_of(hd), lowChan, highChan,
		 range_name(range, rbuf), samplesPerChan, asked, options, flags, rc, set);
	if (!rc) {
		if (plant_on)
			plant_ao_scan(hd->dev->serial, &hd->dev->ao_scan);
		ao_catch_up(hd->dev, hd->dev->ao_scan.t0); /* sample 0 goes out at once */
	}
	return unlock(rc);
}

int ulAOutScanStatus(DaqDeviceHandle h, int *status, TransferStatus *xfer)
{
	return scan_status("ulAOutScanStatus", h, 1, status, xfer);
}

int ulAOutScanWait(DaqDeviceHandle h, unsigned int waitType, long long waitParam, double timeout)
{
	(void)waitParam;
	return wait_scan("ulAOutScanWait", h, 1, waitType, timeout);
}

int ulAOutScanStop(DaqDeviceHandle h)
{
	return scan_stop("ulAOutScanStop", h, 1);
}

int ulAOGetInfoDbl(DaqDeviceHandle h, unsigned int item, unsigned int index, double *value)
{
	(void)index;
	return info_dbl("ulAOGetInfoDbl", h, 1, item, value);
}
