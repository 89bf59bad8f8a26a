/*
 * stubs.c - every other function the wrapper resolves.  The simulated device
 * has no triggers, queues, DIO, counters, timers, events, memory or configuration, so
 * these answer ERR_BAD_DEV_TYPE, as the real library does for such a device;
 * they still count for FAKE_ULDAQ_FAIL.
 */
#include "fake_uldaq.h"

/*
 * A stub only reads the device handle, so only that is declared.  Under the C
 * calling convention the caller owns its arguments, so the callee may ignore
 * any that follow; and ctypes builds each call from the wrapper's argtypes,
 * never from a prototype here.
 */
#define STUB(name)                                      \
	int name(DaqDeviceHandle h)                     \
	{                                               \
		struct handle *hd;                      \
		int rc = begin(#name, h, &hd);          \
		return unlock(rc ? rc : ERR_BAD_DEV_TYPE); \
	}

/* The same for the few functions that take no device handle. */
#define STUB_NO_HANDLE(name)                            \
	int name(void)                                  \
	{                                               \
		int rc;                                 \
		lock();                                 \
		rc = injected(#name, NULL);             \
		return unlock(rc ? rc : ERR_BAD_DEV_TYPE); \
	}

STUB_NO_HANDLE(ulGetInfoStr)
STUB_NO_HANDLE(ulGetConfig)
STUB_NO_HANDLE(ulSetConfig)
STUB_NO_HANDLE(ulGetNetDaqDeviceDescriptor)

/* device */
STUB(ulDaqDeviceConnectionCode) STUB(ulFlashLed)
STUB(ulDevGetConfig) STUB(ulDevGetConfigStr) STUB(ulDevSetConfig)
STUB(ulEnableEvent) STUB(ulDisableEvent)
STUB(ulMemGetInfo) STUB(ulMemRead) STUB(ulMemWrite)

/* analog input: queues, triggers, configuration, temperature */
STUB(ulAInLoadQueue) STUB(ulAInSetTrigger)
STUB(ulAIGetConfig) STUB(ulAISetConfig) STUB(ulAIGetConfigDbl) STUB(ulAISetConfigDbl)
STUB(ulAIGetConfigStr) STUB(ulTIn) STUB(ulTInArray)

/* analog output: triggers, configuration */
STUB(ulAOutSetTrigger) STUB(ulAOGetConfig) STUB(ulAOSetConfig)

/* digital I/O */
STUB(ulDIn) STUB(ulDOut) STUB(ulDBitIn) STUB(ulDBitOut) STUB(ulDInArray) STUB(ulDOutArray)
STUB(ulDConfigPort) STUB(ulDConfigBit) STUB(ulDClearAlarm)
STUB(ulDInScan) STUB(ulDInScanStatus) STUB(ulDInScanStop) STUB(ulDInScanWait)
STUB(ulDInSetTrigger) STUB(ulDOutScan) STUB(ulDOutScanStatus) STUB(ulDOutScanStop)
STUB(ulDOutScanWait) STUB(ulDOutSetTrigger)
STUB(ulDIOGetInfo) STUB(ulDIOGetInfoDbl) STUB(ulDIOGetConfig) STUB(ulDIOSetConfig)

/* counters */
STUB(ulCIn) STUB(ulCRead) STUB(ulCLoad) STUB(ulCClear) STUB(ulCConfigScan)
STUB(ulCInScan) STUB(ulCInScanStatus) STUB(ulCInScanStop) STUB(ulCInScanWait)
STUB(ulCInSetTrigger) STUB(ulCtrGetInfo) STUB(ulCtrGetInfoDbl)
STUB(ulCtrGetConfig) STUB(ulCtrSetConfig)

/* timers */
STUB(ulTmrPulseOutStart) STUB(ulTmrPulseOutStop) STUB(ulTmrPulseOutStatus)
STUB(ulTmrSetTrigger) STUB(ulTmrGetInfo) STUB(ulTmrGetInfoDbl)

/* DAQ input / output */
STUB(ulDaqInScan) STUB(ulDaqInScanStatus) STUB(ulDaqInScanStop) STUB(ulDaqInScanWait)
STUB(ulDaqInSetTrigger) STUB(ulDaqIGetInfo) STUB(ulDaqIGetInfoDbl)
STUB(ulDaqOutScan) STUB(ulDaqOutScanStatus) STUB(ulDaqOutScanStop) STUB(ulDaqOutScanWait)
STUB(ulDaqOutSetTrigger) STUB(ulDaqOGetInfo) STUB(ulDaqOGetInfoDbl)
