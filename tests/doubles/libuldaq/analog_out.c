/*
 * analog_out.c - the AO subsystem: its capabilities, ulAOut and ulAOutArray,
 * validated like the real library, recorded in the log and held on the
 * device's D/A (which the plant, if any, is told about).
 */
#include <stdio.h>

#include "fake_uldaq.h"

/* ---- Capabilities (no connection needed, as for real) ---- */

int ulAOGetInfo(DaqDeviceHandle h, unsigned int item, unsigned int index, long long *value)
{
	struct handle *hd;
	int rc = begin("ulAOGetInfo", h, &hd);

	if (!rc && !ao_chans)
		rc = ERR_BAD_DEV_TYPE;
	if (!rc && !value)
		rc = ERR_BAD_ARG;
	if (!rc) {
		switch (item) {
		case AO_RESOLUTION: *value = RESOLUTION; break;
		case AO_NUM_CHANS: *value = ao_chans; break;
		case AO_NUM_RANGES: *value = num_ao_ranges; break;
		case AO_RANGE:
			if (index < (unsigned int)num_ao_ranges)
				*value = ao_ranges[index];
			else
				rc = ERR_BAD_ARG;
			break;
		/* AoUsb1208hs, which AoUsb1608g extends: these options, a 4 KiB FIFO */
		case AO_SCAN_OPTIONS:
			*value = ao_pacer ? SO_SINGLEIO | SO_BLOCKIO | SO_CONTINUOUS | SO_EXTCLOCK |
					    SO_EXTTRIGGER | SO_RETRIGGER : 0;
			break;
		case AO_HAS_PACER: *value = ao_pacer; break;
		case AO_FIFO_SIZE: *value = ao_pacer ? AO_FIFO_BYTES : 0; break;
		case AO_TRIG_TYPES: *value = 0; break; /* no triggers */
		default: rc = ERR_BAD_INFO_ITEM;
		}
	}
	return unlock(rc);
}

/* ---- Writing ---- */

/* The volts the D/A puts out for v, as AoDevice::calibrateData and the scans'
 * processScanData16 convert it (ideal calibration): the nearest of the 2^16
 * codes, clamped to the range.  NaN gives code 0: what x86 makes of it. */
double dac_volts(int range, unsigned int flags, double v)
{
	const struct range *r = find_range(range);
	double span = r->max - r->min, raw, code;

	raw = (flags & NOSCALEDATA ? v : (v - r->min) / span * (MAX_CODE + 1.0)) + 0.5;
	code = raw >= MAX_CODE ? MAX_CODE : raw > 0 ? (double)(long long)raw : 0;
	return r->min + code * span / (MAX_CODE + 1.0);
}

/* n D/A channels from lo now put out volts (already converted), from time t. */
void set_dac(struct device *dev, int lo, int n, const double *volts, double t)
{
	int i;

	for (i = 0; i < n; i++)
		dev->dac[lo + i] = volts[i];
	if (plant_on)
		plant_ao(dev->serial, t, ao_chans, dev->dac);
}

/* As AoDevice::check_AOut_Args: a value outside the range is refused, never
 * clamped, so a controller bug surfaces as ERR_BAD_DA_VAL.  With NOSCALEDATA
 * the value is a 16-bit code.  NaN is refused too (the real library's
 * comparisons would let it through to an undefined conversion). */
static int ao_value_ok(int range, unsigned int flags, double v)
{
	const struct range *r = find_range(range);

	if (flags & NOSCALEDATA)
		return v >= 0 && v <= MAX_CODE;
	return v >= r->min && v <= r->max;
}

int ulAOut(DaqDeviceHandle h, int channel, int range, unsigned int flags, double data)
{
	struct handle *hd;
	char rbuf[16];
	int rc = begin("ulAOut", h, &hd);

	if (!rc && !ao_chans)
		rc = ERR_BAD_DEV_TYPE;
	if (!rc && (channel < 0 || channel >= ao_chans))
		rc = ERR_BAD_AO_CHAN;
	if (!rc && !in_list(range, ao_ranges, num_ao_ranges))
		rc = ERR_BAD_RANGE;
	if (!rc && !ao_value_ok(range, flags, data))
		rc = ERR_BAD_DA_VAL;
	if (!rc && hd->dev && hd->dev->ao_scan.running)
		rc = ERR_ALREADY_ACTIVE;
	if (!rc && !hd->connected)
		rc = ERR_NO_CONNECTION_ESTABLISHED;
	if (!rc) {
		double v = dac_volts(range, flags, data);

		set_dac(hd->dev, channel, 1, &v, now_s());
	}
	log_line("ulAOut %s %d %s %u %.6f -> %d", serial_of(hd), channel, range_name(range, rbuf),
		 flags, data, rc);
	return unlock(rc);
}

/* As AoDevice::check_AOutArray_Args: everything is checked before anything is
 * written, so a refused array changes no output. */
static int check_ao_array(const struct handle *hd, int lo, int hi, const int *range,
			  unsigned int flags, const double *data)
{
	int i;

	if (!ao_chans)
		return ERR_BAD_DEV_TYPE;
	if (hd->dev && hd->dev->ao_scan.running)
		return ERR_ALREADY_ACTIVE;
	if (lo < 0 || lo > hi || hi >= ao_chans)
		return ERR_BAD_AO_CHAN;
	if (!range || !data)
		return ERR_BAD_BUFFER;
	if (flags & ~(unsigned int)(NOSCALEDATA | NOCALIBRATEDATA))
		return ERR_BAD_FLAG;
	for (i = 0; i <= hi - lo; i++) {
		if (!in_list(range[i], ao_ranges, num_ao_ranges))
			return ERR_BAD_RANGE;
		if (!ao_value_ok(range[i], flags, data[i]))
			return ERR_BAD_DA_VAL;
	}
	return hd->connected ? 0 : ERR_NO_CONNECTION_ESTABLISHED;
}

int ulAOutArray(DaqDeviceHandle h, int lowChan, int highChan, const int *range,
		unsigned int flags, const double *data)
{
	struct handle *hd;
	char rs[MAX_CHANS * 16] = "-", ds[MAX_CHANS * 32] = "-", rbuf[16];
	size_t rl = 0, dl = 0;
	int i, rc = begin("ulAOutArray", h, &hd);

	if (!rc)
		rc = check_ao_array(hd, lowChan, highChan, range, flags, data);
	if (!rc) {
		double v[MAX_CHANS];

		for (i = 0; i <= highChan - lowChan; i++)
			v[i] = dac_volts(range[i], flags, data[i]);
		set_dac(hd->dev, lowChan, highChan - lowChan + 1, v, now_s());
	}
	/* log the arrays only when their length is known to be sane */
	if (range && data && lowChan <= highChan && (long long)highChan - lowChan < MAX_CHANS)
		for (i = 0; i <= highChan - lowChan; i++) {
			rl = append(rs, sizeof rs, rl, "%s%s", i ? "," : "", range_name(range[i], rbuf));
			dl = append(ds, sizeof ds, dl, "%s%.6f", i ? "," : "", data[i]);
		}
	log_line("ulAOutArray %s %d %d %s %u %s -> %d", serial_of(hd), lowChan, highChan, rs,
		 flags, ds, rc);
	return unlock(rc);
}
