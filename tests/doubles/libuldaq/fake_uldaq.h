/*
 * fake_uldaq.h - what the files of the fake libuldaq share (not installed, not
 * seen by the wrapper: ctypes never reads a header).
 *
 * Every function and variable declared here is hidden from the dynamic symbol
 * table, so the library exports exactly the ul* functions (`make check`) and
 * none of these short internal names can be interposed by a same-named symbol
 * elsewhere in the process.
 *
 * The files, by concern:
 *   fake_uldaq.c  the simulated state; locking, handles, FAKE_ULDAQ_FAIL, the log
 *   config.c      the FAKE_ULDAQ_* settings, read on the first call
 *   tables.c      the ULError and Range enums; ulGetErrMsg
 *   device.c      discovery, device life cycle, ulDevGetInfo
 *   analog_in.c   ulAIGetInfo, ulAIn
 *   analog_out.c  ulAOGetInfo, ulAOut, ulAOutArray
 *   scan_ao.c     the paced D/A: ulAOutScan and its status, wait and stop, ulAOGetInfoDbl
 *   scan_ai.c     the paced A/D: ulAInScan and its status, wait and stop, ulAIGetInfoDbl
 *   scan.c        what both scans share: the clock, rates, status counts, waiting
 *   plant.c       the link to the plant server (FAKE_ULDAQ_PLANT)
 *   stubs.c       everything else, ERR_BAD_DEV_TYPE
 */
#ifndef FAKE_ULDAQ_H
#define FAKE_ULDAQ_H

#include <pthread.h>
#include <stddef.h>
#include <stdio.h>

/* ---- The ABI shared with the wrapper (uldaq.h, uldaq/ul_structs.py) ---- */

typedef long long DaqDeviceHandle;

/* Passed by value to ulCreateDaqDevice, so the layout must match exactly. */
typedef struct {
	char productName[64];
	unsigned int productId;
	unsigned int devInterface;
	char devString[64];
	char uniqueId[64];
	char reserved[512];
} DaqDeviceDescriptor;

enum { /* the UlError codes the fake answers with itself */
	ERR_NO_ERROR = 0,
	ERR_BAD_DEV_HANDLE = 2,
	ERR_BAD_DEV_TYPE = 3,
	ERR_DEV_NOT_FOUND = 6,
	ERR_BAD_BUFFER_SIZE = 9,
	ERR_BAD_BUFFER = 10,
	ERR_BAD_RANGE = 13,
	ERR_BAD_AI_CHAN = 14,
	ERR_BAD_INPUT_MODE = 15,
	ERR_ALREADY_ACTIVE = 16,
	ERR_TIMEDOUT = 20,
	ERR_BAD_OPTION = 21,
	ERR_BAD_RATE = 22,
	ERR_BAD_INFO_ITEM = 32,
	ERR_BAD_FLAG = 33,
	ERR_BAD_SAMPLE_COUNT = 34,
	ERR_BAD_ARG = 45,
	ERR_BAD_AO_CHAN = 55,
	ERR_BAD_DA_VAL = 56,
	ERR_NO_CONNECTION_ESTABLISHED = 73
};
enum { USB_IFC = 1 };
enum { AI_DIFFERENTIAL = 1, AI_SINGLE_ENDED = 2, AI_PSEUDO_DIFFERENTIAL = 3 };
enum { NOSCALEDATA = 1, NOCALIBRATEDATA = 2 }; /* AInFlag, AOutFlag, AOutArrayFlag */
enum { AI_VOLTAGE = 1 };                       /* AiChanType */
enum { ERR_MSG_LEN = 512 };
enum { DEV_HAS_AI = 1, DEV_HAS_AO, DEV_HAS_DIO, DEV_HAS_CTR, DEV_HAS_TMR,
       DEV_HAS_DAQI, DEV_HAS_DAQO, DEV_EVENT_TYPES, DEV_MEM_REGIONS };
enum { AI_RESOLUTION = 1, AI_NUM_CHANS, AI_NUM_CHANS_BY_MODE, AI_NUM_CHANS_BY_TYPE,
       AI_CHAN_TYPES, AI_SCAN_OPTIONS, AI_HAS_PACER, AI_NUM_DIFF_RANGES,
       AI_NUM_SE_RANGES, AI_DIFF_RANGE, AI_SE_RANGE, AI_TRIG_TYPES,
       AI_MAX_QUEUE_LENGTH_BY_MODE, AI_QUEUE_TYPES, AI_QUEUE_LIMITS,
       AI_FIFO_SIZE, AI_IEPE_SUPPORTED };
enum { AO_RESOLUTION = 1, AO_NUM_CHANS, AO_SCAN_OPTIONS, AO_HAS_PACER,
       AO_NUM_RANGES, AO_RANGE, AO_TRIG_TYPES, AO_FIFO_SIZE };
enum { INFO_MIN_SCAN_RATE = 1000, INFO_MAX_SCAN_RATE, INFO_MAX_THROUGHPUT,
       INFO_MAX_BURST_RATE, INFO_MAX_BURST_THROUGHPUT }; /* AiInfoItemDbl, AoInfoItemDbl */
enum { /* ScanOption */
	SO_SINGLEIO = 1, SO_BLOCKIO = 2, SO_BURSTIO = 4, SO_CONTINUOUS = 8, SO_EXTCLOCK = 16,
	SO_EXTTRIGGER = 32, SO_RETRIGGER = 64, SO_BURSTMODE = 128
};
enum { SS_IDLE = 0, SS_RUNNING = 1 }; /* ScanStatus */
enum { WAIT_UNTIL_DONE = 1 };         /* WaitType */

/* uldaq.h's TransferStatus (uldaq/ul_structs.py), filled in by the status calls. */
typedef struct {
	unsigned long long currentScanCount;
	unsigned long long currentTotalCount;
	long long currentIndex;
	char reserved[64];
} TransferStatus;

/* ---- Simulated state ---- */

#define MAX_DEVICES 16
#define MAX_CHANS 64
#define MAX_RANGES 16
#define MAX_HANDLES 64
#define MAX_RULES 16
#define FIELD 64 /* size of the descriptor's strings */
#define RESOLUTION 16
#define MAX_CODE ((1 << RESOLUTION) - 1)
#define AO_FIFO_BYTES 4096 /* AoUsb1608g::FIFO_SIZE */
#define CLOCK_HZ 64e6      /* the USB-1608G family's pacer clock (Usb1608g.cpp) */
#define MIN_SCAN_RATE (CLOCK_HZ / 4294967295.0) /* clock / UINT_MAX, both subsystems */
#define MAX_AO_RATE 500000.0 /* AoUsb1608g, per channel; the throughput is that x channels */
#define MAX_AI_RATE 500000.0 /* AiUsb1608g for the GX models; also its throughput */

struct row { /* one set of AI channel values; unset ones fall back to a default */
	double v[MAX_CHANS];
	unsigned char set[MAX_CHANS];
};

/* One paced scan (scan.c), AO or AI.  Nothing runs in the background: each call
 * into the library first brings the scans up to the monotonic clock's now. */
struct scan {
	int running;             /* the library's ScanStatus: RUNNING until the end is noticed */
	int lo, hi, chans, mode, range;
	unsigned int options, flags;
	long long n;             /* samples per channel (scans) in the buffer */
	int continuous;
	double rate, t0;         /* the rate set; scan k is at t0 + k / rate */
	double *data;            /* the caller's buffer */
	double *copy;            /* AO: the table as converted at the start; AI: samples taken */
	long long copy_size;     /* samples the copy holds */
	long long done;          /* scans played (AO) or sampled (AI) so far */
	long long total;         /* samples transferred: what the status counts */
	int ended;               /* AO: the device has played its last sample */
	double t_noticed;        /* AO: when the library notices the end */
};

struct device { /* a simulated device "plugged in" */
	char serial[FIELD];
	/* successful ulAIn calls per channel: picks the FAKE_ULDAQ_AI_FILE row */
	unsigned long ai_reads[MAX_CHANS];
	double dac[MAX_CHANS];   /* what each D/A channel puts out, volts */
	struct scan ao_scan, ai_scan;
};

struct handle { /* what ulCreateDaqDevice handed out */
	DaqDeviceHandle id; /* 0: free slot */
	DaqDeviceDescriptor desc;
	struct device *dev; /* NULL: no such device is plugged in */
	int connected;
};

struct rule { /* one FAKE_ULDAQ_FAIL entry */
	char func[FIELD], serial[FIELD]; /* serial "" matches any device */
	unsigned long nth, calls;
	int code, once;
};

struct range { int code; const char *name; double min, max; };

#pragma GCC visibility push(hidden)

/* tables.c: the real library's enums */
extern const struct ul_error { const char *name, *msg; } errors[]; /* indexed by code */
extern const int num_errors;
extern const struct range ranges[];
extern const int num_ranges;
const struct range *find_range(int code);
const char *range_name(int code, char buf[16]);

/* fake_uldaq.c: the state and the plumbing of every entry point */
extern pthread_mutex_t mutex;
extern int initialized;
extern char product[FIELD];
extern unsigned int product_id;
extern int num_devices, ai_chans, ao_chans, num_ai_ranges, num_ao_ranges;
extern int ai_pacer, ao_pacer;  /* FAKE_ULDAQ_NO_PACER clears them */
extern long ai_burst;           /* FAKE_ULDAQ_AI_BURST: AI samples per USB delivery */
extern int num_rows, num_rules;
extern struct device devices[MAX_DEVICES];
extern int ai_ranges[MAX_RANGES], ao_ranges[MAX_RANGES];
extern struct row ai_default, *ai_rows;
extern struct rule rules[MAX_RULES];
extern struct handle handles[MAX_HANDLES];
extern DaqDeviceHandle next_handle;
extern FILE *log_file;
void lock(void);
int unlock(int rc);
int injected(const char *func, const char *serial);
int begin(const char *func, DaqDeviceHandle h, struct handle **hd);
const char *serial_of(const struct handle *hd);
int in_list(int code, const int *list, int n);
size_t append(char *buf, size_t size, size_t len, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));
void log_line(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* config.c: reads FAKE_ULDAQ_* on the first call */
void init(void);
void die(const char *fmt, ...) __attribute__((format(printf, 1, 2), noreturn));

/* analog_in.c: the A/D's answer for one sample (scripted, or from the plant) */
double ai_sample(int range, unsigned int flags, double volts);
double scripted_ai(struct device *dev, int ch);
const char *mode_name(int mode, char buf[16]);

/* analog_out.c: the D/A's conversion */
double dac_volts(int range, unsigned int flags, double v);
void set_dac(struct device *dev, int lo, int n, const double *volts, double t);

/* scan.c: the clock and what the two scans share */
double now_s(void);
double pacer_rate(double rate, unsigned int options);
long long scans_by(const struct scan *sc, double now);
void catch_up(struct device *dev, double now);
void fill_status(const struct scan *sc, int *status, TransferStatus *xfer);
int scan_status(const char *func, DaqDeviceHandle h, int ao, int *status, TransferStatus *xfer);
int scan_stop(const char *func, DaqDeviceHandle h, int ao);
int info_dbl(const char *func, DaqDeviceHandle h, int ao, unsigned int item, double *value);
int wait_scan(const char *func, DaqDeviceHandle h, int ao, unsigned int type, double timeout);
void stop_scans(struct device *dev, double now);
const char *volts_list(char *buf, size_t size, const double *v, int n);

/* scan_ao.c, scan_ai.c: each scan brought up to now, or stopped */
void ao_catch_up(struct device *dev, double now);
void ao_stop(struct device *dev, double now);
double ao_done_at(const struct scan *sc);
void ai_catch_up(struct device *dev, double now);
void ai_stop(struct device *dev, double now);
double ai_done_at(const struct scan *sc);

/* plant.c: the plant server, if FAKE_ULDAQ_PLANT names one */
extern int plant_on;
void plant_connect(const char *path, const char *log_path);
void plant_ao(const char *serial, double t, int n, const double *volts);
double plant_ai(const char *serial, double t, int ch);
void plant_ai_scan(const char *serial, double t0, double dt, long long count, int lo, int hi,
		   double *out);
void plant_ao_scan(const char *serial, const struct scan *sc);
void plant_ao_stop(const char *serial, double t);
void plant_sync(const char *serial, double t);

#pragma GCC visibility pop

#endif
