/*
 * fake_uldaq.c - a test double for MCC's libuldaq (Universal Library for Linux).
 *
 * The Python `uldaq` package is a ctypes wrapper around libuldaq.so.  Built as
 * libuldaq.so and put first on LD_LIBRARY_PATH, this file lets the real wrapper
 * run without hardware:
 *   - it simulates one or more USB-1608GX-2AO-like devices;
 *   - ulAIn returns scripted volts; ulAOut / ulAOutArray are validated like the
 *     real library does it and recorded in a log file;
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
 * device lacks (scans, DIO, counters, timers, events, memory, configuration)
 * answer ERR_BAD_DEV_TYPE, as the real library does for such a device.
 * Every symbol the wrapper resolves is exported: `make check` verifies it.
 */
#define _GNU_SOURCE /* dladdr(), getline(), strcasecmp() */

#include <ctype.h>
#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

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

enum { /* the UlError codes this file answers with itself */
	ERR_NO_ERROR = 0,
	ERR_BAD_DEV_HANDLE = 2,
	ERR_BAD_DEV_TYPE = 3,
	ERR_DEV_NOT_FOUND = 6,
	ERR_BAD_BUFFER_SIZE = 9,
	ERR_BAD_BUFFER = 10,
	ERR_BAD_RANGE = 13,
	ERR_BAD_AI_CHAN = 14,
	ERR_BAD_INPUT_MODE = 15,
	ERR_BAD_INFO_ITEM = 32,
	ERR_BAD_FLAG = 33,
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

/* ULError names (for FAKE_ULDAQ_FAIL) and the real library's messages (for
 * ulGetErrMsg, from its ErrorMap.cpp), indexed by code. */
static const struct { const char *name, *msg; } errors[] = {
	{"NO_ERROR", "No error has occurred"},
	{"UNHANDLED_EXCEPTION", "Unhandled internal exception"},
	{"BAD_DEV_HANDLE", "Invalid device handle"},
	{"BAD_DEV_TYPE", "This function cannot be used with this device"},
	{"USB_DEV_NO_PERMISSION", "Insufficient permission to access this device"},
	{"USB_INTERFACE_CLAIMED", "USB interface is already claimed"},
	{"DEV_NOT_FOUND", "Device not found"},
	{"DEV_NOT_CONNECTED", "Device not connected or connection lost"},
	{"DEAD_DEV", "Device no longer responding"},
	{"BAD_BUFFER_SIZE", "Buffer too small for operation"},
	{"BAD_BUFFER", "Invalid buffer"},
	{"BAD_MEM_TYPE", "Invalid memory type"},
	{"BAD_MEM_REGION", "Invalid memory region"},
	{"BAD_RANGE", "Invalid range"},
	{"BAD_AI_CHAN", "Invalid analog input channel specified"},
	{"BAD_INPUT_MODE", "Invalid input mode specified"},
	{"ALREADY_ACTIVE", "A background process is already in progress"},
	{"BAD_TRIG_TYPE", "Invalid trigger type specified"},
	{"OVERRUN", "FIFO overrun, data was not transferred from device fast enough"},
	{"UNDERRUN", "FIFO underrun, data was not transferred to device fast enough"},
	{"TIMEDOUT", "Operation timed out"},
	{"BAD_OPTION", "Invalid option specified"},
	{"BAD_RATE", "Invalid sampling rate specified"},
	{"BAD_BURSTIO_COUNT", "Sample count cannot be greater than FIFO size for BURSTIO scans"},
	{"CONFIG_NOT_SUPPORTED", "Configuration not supported"},
	{"BAD_CONFIG_VAL", "Invalid configuration value"},
	{"BAD_AI_CHAN_TYPE", "Invalid analog input channel type specified"},
	{"ADC_OVERRUN", "ADC overrun occurred"},
	{"BAD_TC_TYPE", "Invalid thermocouple type specified"},
	{"BAD_UNIT", "Invalid unit specified"},
	{"BAD_QUEUE_SIZE", "Invalid queue size"},
	{"BAD_CONFIG_ITEM", "Invalid config item specified"},
	{"BAD_INFO_ITEM", "Invalid info item specified"},
	{"BAD_FLAG", "Invalid flag specified"},
	{"BAD_SAMPLE_COUNT", "Invalid sample count specified"},
	{"INTERNAL", "Internal error"},
	{"BAD_COUPLING_MODE", "Invalid coupling mode"},
	{"BAD_SENSOR_SENSITIVITY", "Invalid sensor sensitivity"},
	{"BAD_IEPE_MODE", "Invalid IEPE mode"},
	{"BAD_AI_CHAN_QUEUE", "Invalid channel queue specified"},
	{"BAD_AI_GAIN_QUEUE", "Invalid gain queue specified"},
	{"BAD_AI_MODE_QUEUE", "Invalid mode queue specified"},
	{"FPGA_FILE_NOT_FOUND", "FPGA file not found"},
	{"UNABLE_TO_READ_FPGA_FILE", "Unable to read FPGA file"},
	{"NO_FPGA", "FPGA not loaded"},
	{"BAD_ARG", "Invalid argument"},
	{"MIN_SLOPE_VAL_REACHED", "Minimum slope value reached"},
	{"MAX_SLOPE_VAL_REACHED", "Maximum slope value reached"},
	{"MIN_OFFSET_VAL_REACHED", "Minimum offset value reached"},
	{"MAX_OFFSET_VAL_REACHED", "Maximum offset value reached"},
	{"BAD_PORT_TYPE", "Invalid port type specified"},
	{"WRONG_DIG_CONFIG", "Digital I/O is configured incorrectly"},
	{"BAD_BIT_NUM", "Invalid bit number"},
	{"BAD_PORT_VAL", "Invalid port value specified"},
	{"BAD_RETRIG_COUNT", "Invalid re-trigger count"},
	{"BAD_AO_CHAN", "Invalid analog output channel specified"},
	{"BAD_DA_VAL", "Invalid D/A output value specified"},
	{"BAD_TMR", "Invalid timer specified"},
	{"BAD_FREQUENCY", "Invalid frequency specified"},
	{"BAD_DUTY_CYCLE", "Invalid duty cycle specified"},
	{"BAD_INITIAL_DELAY", "Invalid initial delay specified"},
	{"BAD_CTR", "Invalid counter specified"},
	{"BAD_CTR_VAL", "Invalid counter value specified"},
	{"BAD_DAQI_CHAN_TYPE", "Invalid DAQ input channel type specified"},
	{"BAD_NUM_CHANS", "Invalid number of channels specified"},
	{"BAD_CTR_REG", "Invalid counter register specified"},
	{"BAD_CTR_MEASURE_TYPE", "Invalid counter measurement type specified"},
	{"BAD_CTR_MEASURE_MODE", "Invalid counter measurement mode specified"},
	{"BAD_DEBOUNCE_TIME", "Invalid debounce time specified"},
	{"BAD_DEBOUNCE_MODE", "Invalid debounce mode specified"},
	{"BAD_EDGE_DETECTION", "Invalid edge detection mode specified"},
	{"BAD_TICK_SIZE", "Invalid tick size specified"},
	{"BAD_DAQO_CHAN_TYPE", "Invalid DAQ output channel type specified"},
	{"NO_CONNECTION_ESTABLISHED", "No connection established"},
	{"BAD_EVENT_TYPE", "Invalid event type specified"},
	{"EVENT_ALREADY_ENABLED", "An event handler has already been enabled for this event type"},
	{"BAD_EVENT_SIZE", "Invalid event count specified"},
	{"BAD_CALLBACK_FUCNTION", "Invalid callback function specified"},
	{"BAD_MEM_ADDRESS", "Invalid memory address"},
	{"MEM_ACCESS_DENIED", "Memory access denied"},
	{"DEV_UNAVAILABLE", "Device is not available at time of request"},
	{"BAD_RETRIG_TRIG_TYPE", "Re-trigger option is not supported for the specified trigger type"},
	{"BAD_DEV_VER", "This function cannot be used with this version of the device"},
	{"BAD_DIG_OPERATION", "This digital operation is not supported on the specified port"},
	{"BAD_PORT_INDEX", "Invalid digital port index specified"},
	{"OPEN_CONNECTION", "Temperature input has open connection"},
	{"DEV_NOT_READY", "Device is not ready to send data"},
	{"PACER_OVERRUN", "Pacer overrun, external clock rate too fast"},
	{"BAD_TRIG_CHANNEL", "Invalid trigger channel specified"},
	{"BAD_TRIG_LEVEL", "Invalid trigger level specified"},
	{"BAD_CHAN_ORDER", "Invalid channel order"},
	{"TEMP_OUT_OF_RANGE", "Temperature input is out of range"},
	{"TRIG_THRESHOLD_OUT_OF_RANGE", "Trigger threshold is out of range"},
	{"INCOMPATIBLE_FIRMWARE", "Incompatible firmware version, firmware update required"},
	{"BAD_NET_IFC", "Specified network interface is not available or disconnected"},
	{"BAD_NET_HOST", "Invalid host specified"},
	{"BAD_NET_PORT", "Invalid port specified"},
	{"NET_IFC_UNAVAILABLE", "Network interface used to obtain the device descriptor not available or disconnected"},
	{"NET_CONNECTION_FAILED", "Network connection failed"},
	{"BAD_CONNECTION_CODE", "Invalid connection code"},
	{"CONNECTION_CODE_IGNORED", "Connection code ignored"},
	{"NET_DEV_IN_USE", "Network device already in use"},
	{"BAD_NET_FRAME", "Invalid network frame"},
	{"NET_TIMEOUT", "Network device did not respond within expected time"},
	{"DATA_SOCKET_CONNECTION_FAILED", "Data socket connection failed"},
	{"PORT_USED_FOR_ALARM", "One or more bits on the specified port are used for alarm"},
	{"BIT_USED_FOR_ALARM", "The specified bit is used for alarm"},
	{"CMR_EXCEEDED", "Common - mode voltage range exceeded"},
	{"NET_BUFFER_OVERRUN", "Network buffer overrun, data was not transferred from buffer fast enough"},
	{"BAD_NET_BUFFER", "Invalid network buffer"},
};
#define NUM_ERRORS ((int)(sizeof errors / sizeof errors[0]))

/* The Range enum: names for the configuration and the log, limits for
 * validating and scaling values. */
static const struct range { int code; const char *name; double min, max; } ranges[] = {
	{1, "BIP60VOLTS", -60, 60},        {2, "BIP30VOLTS", -30, 30},
	{3, "BIP15VOLTS", -15, 15},        {4, "BIP20VOLTS", -20, 20},
	{5, "BIP10VOLTS", -10, 10},        {6, "BIP5VOLTS", -5, 5},
	{7, "BIP4VOLTS", -4, 4},           {8, "BIP2PT5VOLTS", -2.5, 2.5},
	{9, "BIP2VOLTS", -2, 2},           {10, "BIP1PT25VOLTS", -1.25, 1.25},
	{11, "BIP1VOLTS", -1, 1},          {12, "BIPPT625VOLTS", -0.625, 0.625},
	{13, "BIPPT5VOLTS", -0.5, 0.5},    {14, "BIPPT25VOLTS", -0.25, 0.25},
	{15, "BIPPT125VOLTS", -0.125, 0.125}, {16, "BIPPT2VOLTS", -0.2, 0.2},
	{17, "BIPPT1VOLTS", -0.1, 0.1},    {18, "BIPPT078VOLTS", -0.078, 0.078},
	{19, "BIPPT05VOLTS", -0.05, 0.05}, {20, "BIPPT01VOLTS", -0.01, 0.01},
	{21, "BIPPT005VOLTS", -0.005, 0.005}, {22, "BIP3VOLTS", -3, 3},
	{23, "BIPPT312VOLTS", -0.312, 0.312}, {24, "BIPPT156VOLTS", -0.156, 0.156},
	{1001, "UNI60VOLTS", 0, 60},       {1002, "UNI30VOLTS", 0, 30},
	{1003, "UNI15VOLTS", 0, 15},       {1004, "UNI20VOLTS", 0, 20},
	{1005, "UNI10VOLTS", 0, 10},       {1006, "UNI5VOLTS", 0, 5},
	{1007, "UNI4VOLTS", 0, 4},         {1008, "UNI2PT5VOLTS", 0, 2.5},
	{1009, "UNI2VOLTS", 0, 2},         {1010, "UNI1PT25VOLTS", 0, 1.25},
	{1011, "UNI1VOLTS", 0, 1},         {1012, "UNIPT625VOLTS", 0, 0.625},
	{1013, "UNIPT5VOLTS", 0, 0.5},     {1014, "UNIPT25VOLTS", 0, 0.25},
	{1015, "UNIPT125VOLTS", 0, 0.125}, {1016, "UNIPT2VOLTS", 0, 0.2},
	{1017, "UNIPT1VOLTS", 0, 0.1},     {1018, "UNIPT078VOLTS", 0, 0.078},
	{1019, "UNIPT05VOLTS", 0, 0.05},   {1020, "UNIPT01VOLTS", 0, 0.01},
	{1021, "UNIPT005VOLTS", 0, 0.005}, {2000, "MA0TO20", 0, 20},
};
#define NUM_RANGES ((int)(sizeof ranges / sizeof ranges[0]))

/* ---- Simulated state ---- */

#define MAX_DEVICES 16
#define MAX_CHANS 64
#define MAX_RANGES 16
#define MAX_HANDLES 64
#define MAX_RULES 16
#define FIELD 64 /* size of the descriptor's strings */
#define RESOLUTION 16
#define MAX_CODE ((1 << RESOLUTION) - 1)

struct row { /* one set of AI channel values; unset ones fall back to a default */
	double v[MAX_CHANS];
	unsigned char set[MAX_CHANS];
};

struct device { /* a simulated device "plugged in" */
	char serial[FIELD];
	/* successful ulAIn calls per channel: picks the FAKE_ULDAQ_AI_FILE row */
	unsigned long ai_reads[MAX_CHANS];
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

/* ctypes releases the GIL around foreign calls, so a multi-threaded caller
 * really calls in parallel: one lock serialises every entry point. */
static pthread_mutex_t mutex = PTHREAD_MUTEX_INITIALIZER;
static int initialized;

static char product[FIELD];
static unsigned int product_id;
static int num_devices, ai_chans, ao_chans, num_ai_ranges, num_ao_ranges;
static int num_rows, num_rules;
static struct device devices[MAX_DEVICES];
static int ai_ranges[MAX_RANGES], ao_ranges[MAX_RANGES];
static struct row ai_default, *ai_rows;
static struct rule rules[MAX_RULES];
static struct handle handles[MAX_HANDLES];
static DaqDeviceHandle next_handle = 1; /* never reused, like the real library */
static FILE *log_file;

/* ---- Configuration ---- */

static void die(const char *fmt, ...) __attribute__((format(printf, 1, 2), noreturn));
static void die(const char *fmt, ...)
{
	va_list ap;

	fputs("fake_uldaq: ", stderr);
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fputc('\n', stderr);
	exit(2);
}

/* An empty variable counts as unset, so a test can blank one out. */
static const char *env(const char *var)
{
	const char *s = getenv(var);
	return s && *s ? s : NULL;
}

/* Copies the next comma-separated field of *p, blanks trimmed, into buf and
 * advances *p; returns 0 once the list is used up ("" is one empty field). */
static int next_field(const char **p, char *buf, size_t size, const char *what)
{
	const char *s = *p, *comma;
	size_t len;

	if (!s)
		return 0;
	comma = strchr(s, ',');
	len = comma ? (size_t)(comma - s) : strlen(s);
	*p = comma ? comma + 1 : NULL;
	while (len && isspace((unsigned char)*s))
		s++, len--;
	while (len && isspace((unsigned char)s[len - 1]))
		len--;
	if (len >= size)
		die("%s: '%.*s' is too long", what, (int)len, s);
	memcpy(buf, s, len);
	buf[len] = '\0';
	return 1;
}

static long parse_long(const char *text, const char *what, long lo, long hi, int base)
{
	char *end;
	long v;

	errno = 0;
	v = strtol(text, &end, base);
	if (errno || end == text || *end || v < lo || v > hi)
		die("%s: '%s' is not a number from %ld to %ld", what, text, lo, hi);
	return v;
}

static long env_long(const char *var, long def, long lo, long hi, int base)
{
	const char *s = env(var);
	return s ? parse_long(s, var, lo, hi, base) : def;
}

static const struct range *find_range(int code)
{
	int i;

	for (i = 0; i < NUM_RANGES; i++)
		if (ranges[i].code == code)
			return &ranges[i];
	return NULL;
}

static void parse_ranges(const char *var, const char *def, int *out, int *count)
{
	const char *p = env(var) ? env(var) : def;
	char name[FIELD];
	int i;

	for (*count = 0; next_field(&p, name, sizeof name, var);) {
		for (i = 0; i < NUM_RANGES && strcasecmp(name, ranges[i].name); i++)
			;
		if (i == NUM_RANGES)
			die("%s: '%s' is not a uldaq.Range name such as BIP10VOLTS", var, name);
		if (*count == MAX_RANGES)
			die("%s: more than %d ranges", var, MAX_RANGES);
		out[(*count)++] = ranges[i].code;
	}
}

/* "1.5, -2, , 0.25": field i is channel i; an empty field leaves it unset. */
static void parse_row(const char *text, struct row *row, const char *what)
{
	char field[FIELD], *end;
	int ch;

	memset(row, 0, sizeof *row);
	for (ch = 0; next_field(&text, field, sizeof field, what); ch++) {
		if (!*field)
			continue;
		if (ch >= ai_chans)
			die("%s: a value for channel %d but the device has %d AI channels",
			    what, ch, ai_chans);
		row->v[ch] = strtod(field, &end);
		if (*end)
			die("%s: '%s' is not a number", what, field);
		row->set[ch] = 1;
	}
}

/* One row per line (same format as FAKE_ULDAQ_AI); blank and # lines skipped. */
static void load_ai_file(const char *path)
{
	FILE *f = fopen(path, "r");
	char *line = NULL, *s, what[64];
	size_t cap = 0;
	int lineno = 0;

	if (!f)
		die("FAKE_ULDAQ_AI_FILE: cannot open '%s': %s", path, strerror(errno));
	while (getline(&line, &cap, f) != -1) {
		lineno++;
		line[strcspn(line, "\r\n")] = '\0';
		for (s = line; isspace((unsigned char)*s); s++)
			;
		if (!*s || *s == '#')
			continue;
		ai_rows = realloc(ai_rows, (size_t)(num_rows + 1) * sizeof *ai_rows);
		if (!ai_rows)
			die("out of memory");
		snprintf(what, sizeof what, "FAKE_ULDAQ_AI_FILE line %d", lineno);
		parse_row(s, &ai_rows[num_rows++], what);
	}
	free(line);
	fclose(f);
}

/* A misspelt FAKE_ULDAQ_FAIL function would never fire, so check that it is
 * one of this library's exports (looked up in the loaded library itself, so
 * no second list of names has to be kept in step). */
static int is_exported(const char *name)
{
	static const char anchor = 0;
	Dl_info info;
	void *self;
	int found;

	if (strncmp(name, "ul", 2))
		return 0;
	if (!dladdr(&anchor, &info) || !(self = dlopen(info.dli_fname, RTLD_LAZY | RTLD_NOLOAD)))
		return 1; /* cannot tell: trust the caller */
	found = dlsym(self, name) != NULL;
	dlclose(self);
	return found;
}

/* A ULError name (DEAD_DEV or ERR_DEAD_DEV, any case) or a number. */
static int parse_error_code(const char *text)
{
	const char *name = strncasecmp(text, "ERR_", 4) ? text : text + 4;
	int i;

	for (i = 1; i < NUM_ERRORS; i++)
		if (!strcasecmp(name, errors[i].name))
			return i;
	if (!isdigit((unsigned char)*text))
		die("FAKE_ULDAQ_FAIL: '%s' is not a uldaq.ULError name such as DEAD_DEV", text);
	return (int)parse_long(text, "FAKE_ULDAQ_FAIL error code", 1, INT_MAX, 10);
}

/* FUNC[@SERIAL]:N:CODE[:once] */
static void parse_rule(char *spec)
{
	char *part[4], *p, *at;
	int n = 1;
	struct rule *r;

	part[0] = spec;
	for (p = spec; n < 4 && (p = strchr(p, ':')); n++) {
		*p++ = '\0';
		part[n] = p;
	}
	if (n < 3 || (n == 4 && strcmp(part[3], "once")))
		die("FAKE_ULDAQ_FAIL: '%s' is not FUNC:N:CODE or FUNC:N:CODE:once", spec);
	if (num_rules == MAX_RULES)
		die("FAKE_ULDAQ_FAIL: more than %d entries", MAX_RULES);
	r = &rules[num_rules++];
	if ((at = strchr(part[0], '@'))) {
		*at = '\0';
		if (strlen(at + 1) >= FIELD)
			die("FAKE_ULDAQ_FAIL: serial '%s' is too long", at + 1);
		strcpy(r->serial, at + 1);
	}
	if (strlen(part[0]) >= FIELD || !is_exported(part[0]))
		die("FAKE_ULDAQ_FAIL: '%s' is not a libuldaq function", part[0]);
	strcpy(r->func, part[0]);
	r->nth = (unsigned long)parse_long(part[1], "FAKE_ULDAQ_FAIL call number", 1, LONG_MAX, 10);
	r->code = parse_error_code(part[2]);
	r->once = n == 4;
}

static void init(void)
{
	char serials[MAX_DEVICES][FIELD], field[4 * FIELD];
	const char *s;
	int i, j, num_serials = 0;

	initialized = 1;
	s = env("FAKE_ULDAQ_PRODUCT") ? env("FAKE_ULDAQ_PRODUCT") : "USB-1608GX-2AO";
	if (strlen(s) >= FIELD)
		die("FAKE_ULDAQ_PRODUCT: '%s' is too long", s);
	strcpy(product, s);
	/* 0x112 is DaqDeviceId::USB_1608GX_2AO in the real library */
	product_id = (unsigned int)env_long("FAKE_ULDAQ_PRODUCT_ID", 0x112, 1, INT_MAX, 0);

	for (s = env("FAKE_ULDAQ_SERIAL"); next_field(&s, field, FIELD, "FAKE_ULDAQ_SERIAL");) {
		if (!*field)
			die("FAKE_ULDAQ_SERIAL: empty serial");
		if (num_serials == MAX_DEVICES)
			die("FAKE_ULDAQ_SERIAL: more than %d serials", MAX_DEVICES);
		strcpy(serials[num_serials++], field);
	}
	num_devices = (int)env_long("FAKE_ULDAQ_DEVICES", num_serials ? num_serials : 1,
				    0, MAX_DEVICES, 10);
	for (i = 0; i < num_devices; i++) {
		if (i < num_serials)
			strcpy(devices[i].serial, serials[i]);
		else /* 01ABCDEF, 01ABCDF0, ... */
			snprintf(devices[i].serial, FIELD, "%08X", 0x01ABCDEFu + (unsigned int)i);
		for (j = 0; j < i; j++)
			if (!strcmp(devices[i].serial, devices[j].serial))
				die("FAKE_ULDAQ_SERIAL: two devices with serial %s", devices[i].serial);
	}

	ai_chans = (int)env_long("FAKE_ULDAQ_AI_CHANNELS", 16, 0, MAX_CHANS, 10);
	ao_chans = (int)env_long("FAKE_ULDAQ_AO_CHANNELS", 2, 0, MAX_CHANS, 10);
	parse_ranges("FAKE_ULDAQ_AI_RANGES", "BIP10VOLTS,BIP5VOLTS,BIP2VOLTS,BIP1VOLTS",
		     ai_ranges, &num_ai_ranges);
	parse_ranges("FAKE_ULDAQ_AO_RANGES", "BIP10VOLTS", ao_ranges, &num_ao_ranges);
	if ((s = env("FAKE_ULDAQ_AI")))
		parse_row(s, &ai_default, "FAKE_ULDAQ_AI");
	if ((s = env("FAKE_ULDAQ_AI_FILE")))
		load_ai_file(s);

	for (s = env("FAKE_ULDAQ_FAIL"); next_field(&s, field, sizeof field, "FAKE_ULDAQ_FAIL");)
		if (*field)
			parse_rule(field);

	if ((s = env("FAKE_ULDAQ_LOG")) && !(log_file = fopen(s, "a")))
		die("FAKE_ULDAQ_LOG: cannot open '%s': %s", s, strerror(errno));
}

/* ---- Plumbing shared by the entry points ---- */

static void lock(void)
{
	pthread_mutex_lock(&mutex);
	if (!initialized)
		init();
}

static int unlock(int rc)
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
static int injected(const char *func, const char *serial)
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
static int begin(const char *func, DaqDeviceHandle h, struct handle **hd)
{
	int rc;

	lock();
	*hd = find_handle(h);
	rc = injected(func, *hd ? (*hd)->desc.uniqueId : NULL);
	return rc ? rc : *hd ? 0 : ERR_BAD_DEV_HANDLE;
}

static const char *serial_of(const struct handle *hd)
{
	return hd ? hd->desc.uniqueId : "-";
}

static const char *range_name(int code, char buf[16])
{
	const struct range *r = find_range(code);

	if (r)
		return r->name;
	snprintf(buf, 16, "%d", code);
	return buf;
}

static int in_list(int code, const int *list, int n)
{
	while (n--)
		if (list[n] == code)
			return 1;
	return 0;
}

/* snprintf that appends at len and never overruns, even once truncated. */
static size_t append(char *buf, size_t size, size_t len, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));
static size_t append(char *buf, size_t size, size_t len, const char *fmt, ...)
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
static void log_line(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void log_line(const char *fmt, ...)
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

	log_line("ulReleaseDaqDevice %s -> %d", serial_of(hd), rc);
	if (!rc)
		memset(hd, 0, sizeof *hd); /* releasing also disconnects */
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
		case AI_SCAN_OPTIONS: case AI_HAS_PACER: case AI_TRIG_TYPES:
		case AI_MAX_QUEUE_LENGTH_BY_MODE: case AI_QUEUE_TYPES: case AI_QUEUE_LIMITS:
		case AI_FIFO_SIZE: case AI_IEPE_SUPPORTED:
			*value = 0; /* no scans, triggers, queues or IEPE */
			break;
		default: rc = ERR_BAD_INFO_ITEM;
		}
	}
	return unlock(rc);
}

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
		case AO_SCAN_OPTIONS: case AO_HAS_PACER: case AO_TRIG_TYPES: case AO_FIFO_SIZE:
			*value = 0; /* no scans or triggers */
			break;
		default: rc = ERR_BAD_INFO_ITEM;
		}
	}
	return unlock(rc);
}

/* ---- Analog input ---- */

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
	return hd->connected ? 0 : ERR_NO_CONNECTION_ESTABLISHED;
}

/* The scripted value for this read of channel ch: its FAKE_ULDAQ_AI_FILE row
 * (the last row holds once the file is used up), else FAKE_ULDAQ_AI, else 0 V.
 * A real converter saturates, so the value is limited to the range. */
static double read_ai(struct device *dev, int ch, int range, unsigned int flags)
{
	const struct range *r = find_range(range);
	unsigned long n = dev->ai_reads[ch]++;
	const struct row *row = NULL;
	double v, counts;

	if (num_rows)
		row = &ai_rows[n < (unsigned long)num_rows ? n : (unsigned long)num_rows - 1];
	v = row && row->set[ch] ? row->v[ch] : ai_default.v[ch];
	if (v < r->min)
		v = r->min;
	if (v > r->max)
		v = r->max;
	if (!(flags & NOSCALEDATA))
		return v;
	counts = (v - r->min) / (r->max - r->min) * (MAX_CODE + 1.0); /* NaN gives 0 */
	return counts >= MAX_CODE ? MAX_CODE : counts > 0 ? (double)(long)counts : 0;
}

static const char *mode_name(int mode, char buf[16])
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
		*data = read_ai(hd->dev, channel, range, flags);
		snprintf(value, sizeof value, " %.6f", *data);
	}
	log_line("ulAIn %s %d %s %s %u -> %d%s", serial_of(hd), channel,
		 mode_name(inputMode, mbuf), range_name(range, rbuf), flags, rc, value);
	return unlock(rc);
}

/* ---- Analog output ---- */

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
	if (!rc && !hd->connected)
		rc = ERR_NO_CONNECTION_ESTABLISHED;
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

/* ---- Errors ---- */

int ulGetErrMsg(unsigned int code, char *msg)
{
	int rc;

	lock();
	rc = injected("ulGetErrMsg", NULL);
	if (!rc && !msg)
		rc = ERR_BAD_BUFFER;
	if (!rc)
		snprintf(msg, ERR_MSG_LEN, "%s",
			 code < (unsigned int)NUM_ERRORS ? errors[code].msg : "Error has no text");
	return unlock(rc);
}

/* ---- Everything else the wrapper resolves: not on this device ---- */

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

/* analog input: scans, configuration, temperature */
STUB(ulAInScan) STUB(ulAInScanStatus) STUB(ulAInScanStop) STUB(ulAInScanWait)
STUB(ulAInLoadQueue) STUB(ulAInSetTrigger) STUB(ulAIGetInfoDbl)
STUB(ulAIGetConfig) STUB(ulAISetConfig) STUB(ulAIGetConfigDbl) STUB(ulAISetConfigDbl)
STUB(ulAIGetConfigStr) STUB(ulTIn) STUB(ulTInArray)

/* analog output: scans, configuration */
STUB(ulAOutScan) STUB(ulAOutScanStatus) STUB(ulAOutScanStop) STUB(ulAOutScanWait)
STUB(ulAOutSetTrigger) STUB(ulAOGetInfoDbl) STUB(ulAOGetConfig) STUB(ulAOSetConfig)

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
