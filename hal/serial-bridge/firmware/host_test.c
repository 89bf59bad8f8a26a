/*
 * Host build of protocol.c and device.c with stub hardware, driven by
 * tests/protocol/test_serial_firmware.py to compare the firmware with the Python codec.
 *
 *   host_test selftest     known answers; exit status 1 on a mismatch
 *   host_test crc          stdin: a hex string a line; stdout: its CRC, 4 hex digits
 *   host_test encode       stdin: "SEQ TYPE PAYLOAD" in hex; stdout: the frame
 *   host_test decode       stdin: a hex byte stream a line, fed one byte at a time then
 *                          stalled; stdout: F:seq:type:payload, C:seq:type (bad CRC)
 *                          and S:frames:discarded:bad_crc:bad_length, space-separated
 *   host_test device       stdin: "MS HEX" lines, bytes arriving at device time MS;
 *                          stdout: what the device sent meanwhile, or "-"
 *   host_test transcript   PROTOCOL.md's worked session: "name HEX" and "dac MS A B"
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "device.h"
#include "protocol.h"

static uint16_t stub_adc[DEVICE_AI_CHANNELS];
static uint32_t stub_us;
static uint32_t now_ms;
static int trace_dac;
static uint8_t tx[4096];
static size_t tx_len;

void hw_dac_write(uint16_t ao0, uint16_t ao1)
{
    if (trace_dac) {
        printf("dac %lu %u %u\n", (unsigned long)now_ms, (unsigned)ao0, (unsigned)ao1);
    }
}

void hw_adc_start(void)
{
}

uint16_t hw_adc_read(uint8_t channel)
{
    return stub_adc[channel % DEVICE_AI_CHANNELS];
}

uint32_t hw_micros(void)
{
    return stub_us;
}

void hw_tx(const uint8_t *data, uint8_t len)
{
    if (tx_len + len > sizeof tx) {
        fprintf(stderr, "host_test: tx buffer full\n");
        exit(2);
    }
    memcpy(tx + tx_len, data, len);
    tx_len += len;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* Parses hex digits, skipping spaces; returns the byte count or -1 on bad input. */
static long parse_hex(const char *s, uint8_t *out, size_t cap)
{
    size_t n = 0;
    int hi = -1;
    for (; *s && *s != '\n' && *s != '\r'; s++) {
        int v;
        if (*s == ' ') continue;
        v = hexval((unsigned char)*s);
        if (v < 0) return -1;
        if (hi < 0) {
            hi = v;
        } else {
            if (n >= cap) return -1;
            out[n++] = (uint8_t)(hi << 4 | v);
            hi = -1;
        }
    }
    return hi < 0 ? (long)n : -1;
}

static void print_hex(const uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) printf("%s%02X", i ? " " : "", p[i]);
}

static char line[1 << 16];
static uint8_t bytes[1 << 15];

static int bad_input(void)
{
    fprintf(stderr, "host_test: bad input line: %s", line);
    return 2;
}

static int mode_crc(void)
{
    while (fgets(line, sizeof line, stdin)) {
        long n = parse_hex(line, bytes, sizeof bytes);
        if (n < 0) return bad_input();
        printf("%04X\n", (unsigned)proto_crc16(bytes, (size_t)n));
    }
    return 0;
}

static int mode_encode(void)
{
    while (fgets(line, sizeof line, stdin)) {
        unsigned seq, type;
        int used = 0;
        uint8_t frame[PROTO_MAX_FRAME];
        long n;
        uint8_t len;
        if (sscanf(line, "%x %x%n", &seq, &type, &used) != 2) return bad_input();
        n = parse_hex(line + used, bytes, sizeof bytes);
        if (n < 0 || n > 255) return bad_input();
        len = proto_encode_frame(frame, (uint8_t)seq, (uint8_t)type, bytes, (uint8_t)n);
        if (len == 0) {
            printf("too-long\n");
        } else {
            print_hex(frame, len);
            printf("\n");
        }
    }
    return 0;
}

static void drain_events(proto_decoder_t *d)
{
    proto_frame_t f;
    proto_event_t ev;
    while ((ev = proto_dec_next(d, &f)) != PROTO_EV_NONE) {
        if (ev == PROTO_EV_FRAME) {
            uint8_t i;
            printf("F:%02X:%02X:", f.seq, f.type);
            for (i = 0; i < f.len; i++) printf("%02X", f.payload[i]);
            printf(" ");
        } else {
            printf("C:%02X:%02X ", f.seq, f.type);
        }
    }
}

static int mode_decode(void)
{
    while (fgets(line, sizeof line, stdin)) {
        proto_decoder_t d;
        long n = parse_hex(line, bytes, sizeof bytes);
        long i;
        if (n < 0) return bad_input();
        proto_dec_init(&d, PROTO_MAX_PAYLOAD);
        for (i = 0; i < n; i++) {
            proto_dec_push(&d, bytes[i]);
            drain_events(&d);
        }
        proto_dec_stall(&d);
        drain_events(&d);
        printf("S:%lu:%lu:%lu:%lu\n", (unsigned long)d.stats.frames,
               (unsigned long)d.stats.discarded_bytes, (unsigned long)d.stats.bad_crc,
               (unsigned long)d.stats.bad_length);
    }
    return 0;
}

static void advance_to(device_t *d, uint32_t t)
{
    while (now_ms < t) {
        now_ms++;
        device_poll(d, now_ms);
    }
}

static int mode_device(void)
{
    static device_t d;
    now_ms = 0;
    device_init(&d, now_ms);
    while (fgets(line, sizeof line, stdin)) {
        unsigned long t;
        int used = 0;
        long n, i;
        if (sscanf(line, "%lu%n", &t, &used) != 1) return bad_input();
        n = parse_hex(line + used, bytes, sizeof bytes);
        if (n < 0) return bad_input();
        tx_len = 0;
        advance_to(&d, (uint32_t)t);
        for (i = 0; i < n; i++) device_rx(&d, bytes[i], now_ms);
        if (tx_len) {
            print_hex(tx, tx_len);
            printf("\n");
        } else {
            printf("-\n");
        }
    }
    return 0;
}

/* One request at device time t_ms; prints it and the device's reply. */
static void step(device_t *d, uint32_t t_ms, const char *name, uint8_t seq, uint8_t type,
                 const uint8_t *payload, uint8_t len)
{
    uint8_t frame[PROTO_MAX_FRAME];
    uint8_t n = proto_encode_frame(frame, seq, type, payload, len);
    uint8_t i;
    advance_to(d, t_ms);
    printf("%s-request ", name);
    print_hex(frame, n);
    printf("\n");
    tx_len = 0;
    for (i = 0; i < n; i++) device_rx(d, frame[i], now_ms);
    printf("%s-reply ", name);
    print_hex(tx, tx_len);
    printf("\n");
}

static void set_inputs(uint32_t us, uint16_t a0, uint16_t a1, uint16_t a2, uint16_t a3)
{
    stub_us = us;
    stub_adc[0] = a0;
    stub_adc[1] = a1;
    stub_adc[2] = a2;
    stub_adc[3] = a3;
}

static int mode_transcript(void)
{
    static device_t d;
    uint8_t p[8];
    trace_dac = 1;
    now_ms = 0;
    device_init(&d, now_ms);

    step(&d, 1000, "hello", 0x00, MSG_HELLO, NULL, 0);

    set_inputs(1234567u, 512, 634, 512, 430);
    proto_put_u16(p, 2048);
    proto_put_u16(p + 2, 3071);
    step(&d, 1234, "exchange", 0x01, MSG_EXCHANGE, p, 4);

    step(&d, 1244, "zero", 0x02, MSG_ZERO, NULL, 0);

    /* The host goes quiet after seq 3; the device trips more than 50 ms later. */
    set_inputs(1300250u, 512, 640, 512, 431);
    proto_put_u16(p, 3071);
    proto_put_u16(p + 2, 1024);
    step(&d, 1300, "exchange-3", 0x03, MSG_EXCHANGE, p, 4);
    set_inputs(1400250u, 512, 652, 512, 433);
    step(&d, 1400, "exchange-watchdog", 0x04, MSG_EXCHANGE, p, 4);

    proto_put_u16(p, 0);
    step(&d, 1410, "set-watchdog-0", 0x05, MSG_SET_WATCHDOG, p, 2);
    proto_put_u16(p, 100);
    step(&d, 1420, "set-watchdog", 0x06, MSG_SET_WATCHDOG, p, 2);

    /* Beyond the document: clamping, and a frame hidden behind a false sync. */
    set_inputs(1430000u, 767, 652, 256, 433);
    proto_put_u16(p, 0xFFFF);
    proto_put_u16(p + 2, 0);
    step(&d, 1430, "exchange-clamp", 0x07, MSG_EXCHANGE, p, 4);
    {
        static const uint8_t garbage[] = {0x00, PROTO_SYNC0, PROTO_SYNC1, 0x3C};
        uint8_t frame[PROTO_MAX_FRAME];
        uint8_t n, i;
        set_inputs(1440000u, 1023, 652, 0, 433);
        proto_put_u16(p, 2048);
        proto_put_u16(p + 2, 2048);
        n = proto_encode_frame(frame, 0x08, MSG_EXCHANGE, p, 4);
        advance_to(&d, 1440);
        tx_len = 0;
        for (i = 0; i < sizeof garbage; i++) device_rx(&d, garbage[i], now_ms);
        for (i = 0; i < n; i++) device_rx(&d, frame[i], now_ms);
        printf("hidden-immediate ");
        print_hex(tx, tx_len);
        printf("\n");
        while (tx_len == 0 && now_ms < 1450) advance_to(&d, now_ms + 1);
        printf("hidden-reply %lu ", (unsigned long)now_ms);
        print_hex(tx, tx_len);
        printf("\n");
    }
    return 0;
}

static int fails;

static void check(int ok, const char *what)
{
    if (!ok) {
        fprintf(stderr, "host_test selftest: FAILED %s\n", what);
        fails++;
    }
}

static int mode_selftest(void)
{
    static const uint8_t kat[] = "123456789";
    static const uint8_t hello[] = {0xA5, 0x5A, 0x00, 0x00, 0x01, 0xDC, 0xBD};
    static const uint8_t stream[] = {0x5A, 0xA5, 0xA5, 0x5A, 0xFF, 0xA5, 0x5A,
                                     0x00, 0x00, 0x01, 0xDC, 0xBD};
    uint8_t frame[PROTO_MAX_FRAME];
    proto_decoder_t d;
    proto_frame_t f;
    size_t i;
    int got = 0;

    check(proto_crc16(kat, 9) == 0x29B1u, "CRC-16/CCITT-FALSE of \"123456789\" is 0x29B1");
    check(proto_encode_frame(frame, 0, MSG_HELLO, NULL, 0) == sizeof hello &&
              memcmp(frame, hello, sizeof hello) == 0,
          "HELLO request encodes as in PROTOCOL.md");
    check(proto_encode_frame(frame, 0, MSG_HELLO, frame, PROTO_MAX_PAYLOAD + 1u) == 0,
          "an oversize payload is refused");
    check(DEVICE_AO_ZERO_CODE == 2048u, "0 V is code 2048");

    proto_dec_init(&d, PROTO_MAX_PAYLOAD);
    for (i = 0; i < sizeof stream; i++) {
        proto_dec_push(&d, stream[i]);
        while (proto_dec_next(&d, &f) == PROTO_EV_FRAME) got++;
    }
    check(got == 1 && d.stats.bad_length == 1 && d.stats.discarded_bytes == 5,
          "garbage and an oversize length before a frame");
    if (fails) return 1;
    printf("host_test selftest: ok\n");
    return 0;
}

int main(int argc, char **argv)
{
    const char *mode = argc > 1 ? argv[1] : "selftest";
    if (strcmp(mode, "selftest") == 0) return mode_selftest();
    if (strcmp(mode, "crc") == 0) return mode_crc();
    if (strcmp(mode, "encode") == 0) return mode_encode();
    if (strcmp(mode, "decode") == 0) return mode_decode();
    if (strcmp(mode, "device") == 0) return mode_device();
    if (strcmp(mode, "transcript") == 0) return mode_transcript();
    fprintf(stderr, "usage: host_test selftest|crc|encode|decode|device|transcript\n");
    return 2;
}
