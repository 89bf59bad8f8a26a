/*
 * config.c - reads the FAKE_ULDAQ_* variables (README.md lists them) on the
 * first call into the library.  A bad setting stops the process with a
 * message: a double that silently ignores a typo gives green tests that test
 * nothing.
 */
#define _GNU_SOURCE /* dladdr(), getline(), strcasecmp() */

#include <ctype.h>
#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "fake_uldaq.h"

void die(const char *fmt, ...)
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


static void parse_ranges(const char *var, const char *def, int *out, int *count)
{
	const char *p = env(var) ? env(var) : def;
	char name[FIELD];
	int i;

	for (*count = 0; next_field(&p, name, sizeof name, var);) {
		for (i = 0; i < num_ranges && strcasecmp(name, ranges[i].name); i++)
			;
		if (i == num_ranges)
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

	for (i = 1; i < num_errors; i++)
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

/* FAKE_ULDAQ_NO_PACER: "ao", "ai", "ai,ao", or "1" for both. */
static void parse_no_pacer(void)
{
	const char *p = env("FAKE_ULDAQ_NO_PACER");
	char name[FIELD];

	ai_pacer = ao_pacer = 1;
	while (next_field(&p, name, sizeof name, "FAKE_ULDAQ_NO_PACER")) {
		if (!strcasecmp(name, "ao") || !strcmp(name, "1"))
			ao_pacer = 0;
		if (!strcasecmp(name, "ai") || !strcmp(name, "1"))
			ai_pacer = 0;
		if (strcasecmp(name, "ao") && strcasecmp(name, "ai") && strcmp(name, "1"))
			die("FAKE_ULDAQ_NO_PACER: '%s' is not ao, ai or 1 (both)", name);
	}
}

void init(void)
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

	parse_no_pacer();
	ai_burst = env_long("FAKE_ULDAQ_AI_BURST", 128, 1, 1L << 20, 10);

	if ((s = env("FAKE_ULDAQ_LOG")) && !(log_file = fopen(s, "a")))
		die("FAKE_ULDAQ_LOG: cannot open '%s': %s", s, strerror(errno));
	if ((s = env("FAKE_ULDAQ_PLANT")))
		plant_connect(s, env("FAKE_ULDAQ_LOG"));
}
