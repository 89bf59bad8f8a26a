/*
 * plant.c - the link to the plant server (plant_server.py) that FAKE_ULDAQ_PLANT
 * names: a Unix socket, one line per request and one per reply, asked
 * synchronously inside the call that needs it, under the library's lock.  No
 * thread and no callback into the caller's Python: the server is another
 * process, so it outlives a host that is killed and plays the rest of a scan.
 *
 * Requests (times on CLOCK_MONOTONIC, shared by every process of the machine):
 *   hello LOG                          the double's log (FAKE_ULDAQ_LOG, absolute), or -
 *   ao SERIAL T V0 V1 ...              every D/A channel's volts from time T on
 *   ai SERIAL T CH                     -> ok VOLTS: A/D channel CH at time T
 *   ais SERIAL T0 DT COUNT LO HI       -> ok V...: COUNT scans of LO..HI, at T0 + k DT
 *   aos SERIAL T0 DT N LO HI CONT V... the D/A scan: N scans of LO..HI from T0
 *   aostop SERIAL T                    the D/A scan stopped at T (its D/A holds)
 *   sync SERIAL T                      the double's log shows the scan up to T
 * Every reply starts with "ok"; anything else stops the process with a message.
 */
#define _GNU_SOURCE /* MSG_NOSIGNAL */

#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "fake_uldaq.h"

int plant_on;
static int sock = -1;

struct text { char *p; size_t len, cap; };

static void add(struct text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void add(struct text *t, const char *fmt, ...)
{
	va_list ap;
	int n;

	for (;;) {
		va_start(ap, fmt);
		n = vsnprintf(t->p + t->len, t->cap - t->len, fmt, ap);
		va_end(ap);
		if (n >= 0 && t->len + (size_t)n < t->cap)
			break;
		t->cap = t->cap * 2 + (size_t)(n > 0 ? n : 0) + 256;
		if (!(t->p = realloc(t->p, t->cap)))
			die("out of memory");
		if (!t->len)
			t->p[0] = '\0';
	}
	t->len += (size_t)n;
}

/* Sends the line in *t (newline added) and returns the reply after "ok",
 * valid until the next request. */
static const char *ask(struct text *t)
{
	static char *reply;
	static size_t cap;
	size_t len = 0, sent = 0;
	ssize_t n;

	add(t, "\n");
	while (sent < t->len) {
		n = send(sock, t->p + sent, t->len - sent, MSG_NOSIGNAL);
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0)
			die("FAKE_ULDAQ_PLANT: the plant server is gone (%s)", strerror(errno));
		sent += (size_t)n;
	}
	free(t->p);
	for (;;) { /* one byte at a time: the reply is short, and nothing follows it */
		if (len + 1 >= cap && !(reply = realloc(reply, cap = cap * 2 + 256)))
			die("out of memory");
		n = recv(sock, reply + len, 1, 0);
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0)
			die("FAKE_ULDAQ_PLANT: the plant server closed the connection");
		if (reply[len] == '\n')
			break;
		len++;
	}
	reply[len] = '\0';
	if (strncmp(reply, "ok", 2))
		die("FAKE_ULDAQ_PLANT: the plant server answered: %s", reply);
	return reply + 2;
}

void plant_connect(const char *path, const char *log_path)
{
	struct sockaddr_un addr;
	struct text t = {0};

	memset(&addr, 0, sizeof addr);
	addr.sun_family = AF_UNIX;
	if (strlen(path) >= sizeof addr.sun_path)
		die("FAKE_ULDAQ_PLANT: '%s' is too long for a socket path", path);
	strcpy(addr.sun_path, path);
	if ((sock = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0)) < 0 ||
	    connect(sock, (struct sockaddr *)&addr, sizeof addr) < 0)
		die("FAKE_ULDAQ_PLANT: cannot connect to '%s': %s", path, strerror(errno));
	plant_on = 1;
	if (log_path) { /* the server's working directory is not ours */
		char *full = realpath(log_path, NULL);

		add(&t, "hello %s", full ? full : log_path);
		free(full);
	} else {
		add(&t, "hello -");
	}
	ask(&t);
}

void plant_ao(const char *serial, double t, int n, const double *volts)
{
	struct text q = {0};
	int i;

	add(&q, "ao %s %.17g", serial, t);
	for (i = 0; i < n; i++)
		add(&q, " %.17g", volts[i]);
	ask(&q);
}

/* Parses count numbers off the reply. */
static void numbers(const char *s, double *out, long long count)
{
	char *end;
	long long i;

	for (i = 0; i < count; i++, s = end) {
		out[i] = strtod(s, &end);
		if (end == s)
			die("FAKE_ULDAQ_PLANT: the plant server sent too few values");
	}
}

double plant_ai(const char *serial, double t, int ch)
{
	struct text q = {0};
	double v;

	add(&q, "ai %s %.17g %d", serial, t, ch);
	numbers(ask(&q), &v, 1);
	return v;
}

void plant_ai_scan(const char *serial, double t0, double dt, long long count, int lo, int hi,
		   double *out)
{
	struct text q = {0};

	add(&q, "ais %s %.17g %.17g %lld %d %d", serial, t0, dt, count, lo, hi);
	numbers(ask(&q), out, count * (hi - lo + 1));
}

void plant_ao_scan(const char *serial, const struct scan *sc)
{
	struct text q = {0};
	long long i;

	add(&q, "aos %s %.17g %.17g %lld %d %d %d", serial, sc->t0, 1.0 / sc->rate, sc->n, sc->lo,
	    sc->hi, sc->continuous);
	for (i = 0; i < sc->copy_size; i++)
		add(&q, " %.17g", sc->copy[i]);
	ask(&q);
}

void plant_ao_stop(const char *serial, double t)
{
	struct text q = {0};

	add(&q, "aostop %s %.17g", serial, t);
	ask(&q);
}

void plant_sync(const char *serial, double t)
{
	struct text q = {0};

	add(&q, "sync %s %.17g", serial, t);
	ask(&q);
}
