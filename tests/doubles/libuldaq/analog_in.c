/*
 * analog_in.c - the AI subsystem: its capabilities and ulAIn, answering the
 * scripted volts (FAKE_ULDAQ_AI, FAKE_ULDAQ_AI_FILE), or the plant's
 * (FAKE_ULDAQ_PLANT), after the real library's argument checks.
 */
#include <stdio.h>

#include "fake_uldaq.h"

/* ---- Capabilities (no connection needed, as for real) ---- */

static int ai_chans_in_mode(int mode)
{
	return mode == AI_SINGLE_ENDED ? ai_chans : mode == AI_DIFFERENTIAL ? ai_chans / 2 : 0;
}

int ulAIGetInfo(DaqDeviceHandle h, unsigned int item, unsigned int index, long long *value)
{
	struct handle *hd;
	int rc = begin("ulAIGetInfo", h, &hd);

	if (!rc && !ai_chans)
		rc = ERR_BAD_DEV_TYPE;
	if (!rc && !value)
		rc = ERR_BAD_ARG;
	if (!rc) {
		switch (item) {
		case AI_RESOLUTION: *value = RESOLUTION; break;
		case AI_NUM_CHANS: *value = ai_chans; break;
		case AI_NUM_CHANS_BY_MODE: *value = ai_chans_in_mode((int)index); break;
		case AI_NUM_CHANS_BY_TYPE: *value = index == AI_VOLTAGE ? ai_chans : 0; break;
		case AI_CHAN_TYPES: *value = AI_VOLTAGE; break;
		/* single-ended and differential offer the same ranges, as on the 1608G */
		case AI_NUM_DIFF_RANGES: case AI_NUM_SE_RANGES: *value = num_ai_ranges; break;
		case AI_DIFF_RANGE: case AI_SE_RANGE:
			if (index < (unsigned int)num_ai_ranges)
				*value = ai_ranges[index];
			else
				rc = ERR_BAD_ARG;
			break;
		/* AiUsb1608g: the options it accepts (not BURSTIO), an 8 KiB FIFO */
		case AI_SCAN_OPTIONS:
			*value = ai_pacer ? SO_SINGLEIO | SO_BLOCKIO | SO_CONTINUOUS | SO_EXTCLOCK |
					    SO_EXTTRIGGER | SO_RETRIGGER | SO_BURSTMODE : 0;
			break;
		case AI_HAS_PACER: *value = ai_pacer; break;
		case AI_FIFO_SIZE: *value = ai_pacer ? 8 * 1024 : 0; break;
		case AI_TRIG_TYPES: case AI_MAX_QUEUE_LENGTH_BY_MODE: case AI_QUEUE_TYPES:
		case AI_QUEUE_LIMITS: case AI_IEPE_SUPPORTED:
			*value = 0; /* no triggers, queues or IEPE */
			break;
		default: rc = ERR_BAD_INFO_ITEM;
		}
	}
	return unlock(rc);
}

/* ---- Reading ---- */

/* The checks of ulc.cpp + AiDevice::check_AIn_Args, in the same order. */
static int check_ai(const struct handle *hd, int ch, int mode, int range, unsigned int flags,
		    const double *data)
{
	if (!ai_chans)
		return ERR_BAD_DEV_TYPE;
	if (!data)
		return ERR_BAD_ARG;
	if (mode != AI_SINGLE_ENDED && mode != AI_DIFFERENTIAL)
		return ERR_BAD_INPUT_MODE;
	if (ch < 0 || ch >= ai_chans_in_mode(mode))
		return ERR_BAD_AI_CHAN;
	if (!in_list(range, ai_ranges, num_ai_ranges))
		return ERR_BAD_RANGE;
	if (flags & ~(unsigned int)(NOSCALEDATA | NOCALIBRATEDATA))
		return ERR_BAD_FLAG;
	if (hd->dev && hd->dev->ai_scan.running)
		return ERR_ALREADY_ACTIVE;
	return hd->connected ? 0 : ERR_NO_CONNECTION_ESTABLISHED;
}

/* The scripted value for this read of channel ch: its FAKE_ULDAQ_AI_FILE row
 * (the last row holds once the file is used up), else FAKE_ULDAQ_AI, else 0 V.
 * Every sample counts as a read, single-point or scanned. */
double scripted_ai(struct device *dev, int ch)
{
	unsigned long n = dev->ai_reads[ch]++;
	const struct row *row = NULL;

	if (num_rows)
		row = &ai_rows[n < (unsigned long)num_rows ? n : (unsigned long)num_rows - 1];
	return row && row->set[ch] ? row->v[ch] : ai_default.v[ch];
}

/* What the A/D reports for `volts` at its input.  A real converter saturates,
 * so the value is limited to the range; NOSCALEDATA gives the 16-bit code. */
double ai_sample(int range, unsigned int flags, double v)
{
	const struct range *r = find_range(range);
	double counts;

	if (v < r->min)
		v = r->min;
	if (v > r->max)
		v = r->max;
	if (!(flags & NOSCALEDATA))
		return v;
	counts = (v - r->min) / (r->max - r->min) * (MAX_CODE + 1.0); /* NaN gives 0 */
	return counts >= MAX_CODE ? MAX_CODE : counts > 0 ? (double)(long)counts : 0;
}

const char *mode_name(int mode, char buf[16])
{
	switch (mode) {
	case AI_DIFFERENTIAL: return "DIFFERENTIAL";
	case AI_SINGLE_ENDED: return "SINGLE_ENDED";
	case AI_PSEUDO_DIFFERENTIAL: return "PSEUDO_DIFFERENTIAL";
	}
	snprintf(buf, 16, "%d", mode);
	return buf;
}

int ulAIn(DaqDeviceHandle h, int channel, int inputMode, int range, unsigned int flags,
	  double *data)
{
	struct handle *hd;
	char mbuf[16], rbuf[16], value[32] = "";
	int rc = begin("ulAIn", h, &hd);

	if (!rc)
		rc = check_ai(hd, channel, inputMode, range, flags, data);
	if (!rc) {
		struct device *dev = hd->dev;
		double v = plant_on ? plant_ai(dev->serial, now_s(), channel) : scripted_ai(dev, channel);

		*data = ai_sample(range, flags, v);
		snprintf(value, sizeof value, " %.6f", *data);
	}
	log_line("ulAIn %s %d %s %s %u -> %d%s", serial_of(hd), channel,
		 mode_name(inputMode, mbuf), range_name(range, rbuf), flags, rc, value);
	return unlock(rc);
}
