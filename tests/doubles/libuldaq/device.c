/*
 * device.c - discovery, the device life cycle and the device's capabilities:
 * what a test needs to find, open and close a simulated device.
 */
#include <string.h>

#include "fake_uldaq.h"

/* ---- Discovery and device life cycle ---- */

static void fill_descriptor(DaqDeviceDescriptor *d, const struct device *dev)
{
	memset(d, 0, sizeof *d);
	strcpy(d->productName, product);
	d->productId = product_id;
	d->devInterface = USB_IFC;
	strcpy(d->devString, product); /* the real library copies the name too */
	strcpy(d->uniqueId, dev->serial);
}

int ulGetDaqDeviceInventory(unsigned int interfaceTypes, DaqDeviceDescriptor *descs,
			    unsigned int *numDescs)
{
	unsigned int i, found;
	int rc;

	lock();
	if ((rc = injected("ulGetDaqDeviceInventory", NULL)))
		return unlock(rc);
	if (!numDescs)
		return unlock(ERR_BAD_ARG);
	found = (interfaceTypes & USB_IFC) ? (unsigned int)num_devices : 0;
	if (*numDescs < found) /* the real library still reports the count */
		rc = ERR_BAD_BUFFER_SIZE;
	else if (found && !descs)
		rc = ERR_BAD_BUFFER;
	else
		for (i = 0; i < found; i++)
			fill_descriptor(&descs[i], &devices[i]);
	*numDescs = found;
	return unlock(rc);
}

/* Like the real library: one handle per (productId, serial), handed out again
 * when asked twice; an unknown product gets 0 (the wrapper then raises
 * BAD_DESCRIPTOR); any serial is accepted and only ulConnectDaqDevice finds
 * out whether that device is plugged in. */
DaqDeviceHandle ulCreateDaqDevice(DaqDeviceDescriptor desc)
{
	struct handle *slot = NULL;
	DaqDeviceHandle id = 0;
	int i;

	lock();
	/* the caller's strings need not be terminated */
	desc.productName[FIELD - 1] = desc.devString[FIELD - 1] = desc.uniqueId[FIELD - 1] = '\0';
	if (!injected("ulCreateDaqDevice", desc.uniqueId) && desc.productId == product_id) {
		for (i = 0; i < MAX_HANDLES && !id; i++) {
			struct handle *hd = &handles[i];

			if (hd->id && hd->desc.productId == desc.productId &&
			    !strcmp(hd->desc.uniqueId, desc.uniqueId))
				id = hd->id;
			else if (!hd->id && !slot)
				slot = hd;
		}
		if (!id && slot) {
			slot->id = id = next_handle++;
			slot->desc = desc;
			slot->connected = 0;
			slot->dev = NULL;
			for (i = 0; i < num_devices; i++)
				if (!strcmp(devices[i].serial, desc.uniqueId))
					slot->dev = &devices[i];
		}
	}
	pthread_mutex_unlock(&mutex);
	return id;
}

int ulReleaseDaqDevice(DaqDeviceHandle h)
{
	struct handle *hd;
	int rc = begin("ulReleaseDaqDevice", h, &hd);

	if (!rc && hd->dev)
		stop_scans(hd->dev, now_s()); /* releasing also disconnects */
	log_line("ulReleaseDaqDevice %s -> %d", serial_of(hd), rc);
	if (!rc)
		memset(hd, 0, sizeof *hd);
	return unlock(rc);
}

int ulConnectDaqDevice(DaqDeviceHandle h)
{
	struct handle *hd;
	int rc = begin("ulConnectDaqDevice", h, &hd);

	if (!rc && !hd->dev)
		rc = ERR_DEV_NOT_FOUND;
	if (!rc)
		hd->connected = 1; /* connecting again is fine, as for real */
	log_line("ulConnectDaqDevice %s -> %d", serial_of(hd), rc);
	return unlock(rc);
}

int ulDisconnectDaqDevice(DaqDeviceHandle h)
{
	struct handle *hd;
	int rc = begin("ulDisconnectDaqDevice", h, &hd);

	if (!rc && hd->dev)
		stop_scans(hd->dev, now_s()); /* DaqDevice::disconnectIoDevices */
	if (!rc)
		hd->connected = 0;
	log_line("ulDisconnectDaqDevice %s -> %d", serial_of(hd), rc);
	return unlock(rc);
}

int ulIsDaqDeviceConnected(DaqDeviceHandle h, int *connected)
{
	struct handle *hd;
	int rc = begin("ulIsDaqDeviceConnected", h, &hd);

	if (!rc && !connected)
		rc = ERR_BAD_ARG;
	if (!rc)
		*connected = hd->connected;
	return unlock(rc);
}

int ulGetDaqDeviceDescriptor(DaqDeviceHandle h, DaqDeviceDescriptor *desc)
{
	struct handle *hd;
	int rc = begin("ulGetDaqDeviceDescriptor", h, &hd);

	if (!rc && !desc)
		rc = ERR_BAD_ARG;
	if (!rc)
		*desc = hd->desc;
	return unlock(rc);
}

/* ---- Capabilities (no connection needed, as for real) ---- */

int ulDevGetInfo(DaqDeviceHandle h, unsigned int item, unsigned int index, long long *value)
{
	struct handle *hd;
	int rc = begin("ulDevGetInfo", h, &hd);

	(void)index;
	if (!rc && !value)
		rc = ERR_BAD_ARG;
	if (!rc) {
		switch (item) {
		case DEV_HAS_AI: *value = ai_chans > 0; break;
		case DEV_HAS_AO: *value = ao_chans > 0; break;
		case DEV_HAS_DIO: case DEV_HAS_CTR: case DEV_HAS_TMR: case DEV_HAS_DAQI:
		case DEV_HAS_DAQO: case DEV_EVENT_TYPES: case DEV_MEM_REGIONS:
			*value = 0; /* not simulated */
			break;
		default: rc = ERR_BAD_INFO_ITEM;
		}
	}
	return unlock(rc);
}
