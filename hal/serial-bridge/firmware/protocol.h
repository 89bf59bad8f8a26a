/*
 * Framing for the prctl serial bridge (../PROTOCOL.md): CRC, frame encoding and the
 * resynchronising stream decoder.
 *
 * Portable C99 with no AVR headers, so the host build (make host-test) runs the very
 * code the microcontroller runs and the Python tests can compare it byte for byte
 * with src/prctl/boards/serial/protocol/.
 */
#ifndef PRCTL_PROTOCOL_H
#define PRCTL_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __AVR__
#include <avr/pgmspace.h>
/* Constant tables stay in flash: RAM is 2 KiB. */
#define PROTO_FLASH PROGMEM
#define PROTO_FLASH_U16(p) pgm_read_word(p)
#else
#define PROTO_FLASH
#define PROTO_FLASH_U16(p) (*(p))
#endif

/* 2 adds device pacing (../PROTOCOL.md, Version 2): make PROTOCOL=2. */
#ifndef PROTO_VERSION
#define PROTO_VERSION 1u
#endif
#define PROTO_SYNC0 0xA5u
#define PROTO_SYNC1 0x5Au
#define PROTO_HEADER_LEN 5u /* sync x2, length, sequence, type */
#define PROTO_CRC_LEN 2u
#define PROTO_OVERHEAD (PROTO_HEADER_LEN + PROTO_CRC_LEN)
#define PROTO_CRC_START 2u /* the CRC covers length, seq, type and payload */
#define PROTO_MAX_PAYLOAD 64u
#define PROTO_MAX_FRAME (PROTO_OVERHEAD + PROTO_MAX_PAYLOAD)
#define PROTO_DEFAULT_WATCHDOG_MS 50u
#define PROTO_MAX_WATCHDOG_MS 1000u
#define PROTO_INTER_BYTE_TIMEOUT_MS 2u

enum {
    MSG_HELLO = 0x01,
    MSG_EXCHANGE = 0x02,
    MSG_ZERO = 0x03,
    MSG_SET_WATCHDOG = 0x04,
    MSG_PACE_QUEUE = 0x05, /* version 2 */
    MSG_PACE_START = 0x06,
    MSG_PACE_ROWS = 0x07,
    MSG_REPLY_BIT = 0x80,
    MSG_ERROR = 0xFF
};

enum { ERR_BAD_CRC = 0x01, ERR_BAD_LENGTH = 0x02, ERR_UNKNOWN_TYPE = 0x03, ERR_BAD_VALUE = 0x04 };

enum {
    STATUS_WATCHDOG_TRIPPED = 0x01,
    STATUS_OUTPUT_CLAMPED = 0x02,
    STATUS_RX_DISCARDED = 0x04,
    STATUS_UNDERRUN = 0x08,  /* version 2: the queue ran dry before the table's end */
    STATUS_ROWS_LOST = 0x10  /* version 2: rows not fetched in time were overwritten */
};

/* CRC-16/CCITT-FALSE a byte at a time from a 256-entry table in flash (512 bytes of the
 * 32 KiB): 23 cycles a byte on the AVR against 63 for the table-less shift-and-xor form
 * (the AVR shifts a 16-bit word one bit per instruction), and the CRC runs on every
 * byte received and sent. Inline: it is a handful of instructions. */
extern const uint16_t proto_crc_table[256] PROTO_FLASH;

static inline uint16_t proto_crc_step(uint16_t crc, uint8_t byte)
{
    return (uint16_t)((crc << 8) ^ PROTO_FLASH_U16(&proto_crc_table[(uint8_t)((crc >> 8) ^ byte)]));
}

uint16_t proto_crc16(const uint8_t *data, size_t len);

/* Writes len + PROTO_OVERHEAD bytes to out; returns that count, or 0 if len is too long. */
uint8_t proto_encode_frame(uint8_t *out, uint8_t seq, uint8_t type, const uint8_t *payload,
                           uint8_t len);

void proto_put_u16(uint8_t *p, uint16_t v);
void proto_put_u32(uint8_t *p, uint32_t v);
uint16_t proto_get_u16(const uint8_t *p);

typedef struct {
    uint32_t frames;
    uint32_t discarded_bytes; /* every byte not delivered inside a valid frame */
    uint32_t bad_crc;
    uint32_t bad_length; /* length bytes above the bound */
} proto_stats_t;

typedef struct {
    uint8_t seq;
    uint8_t type;
    uint8_t len;
    const uint8_t *payload; /* into the decoder: valid until the next proto_dec_* call */
} proto_frame_t;

typedef enum { PROTO_EV_NONE = 0, PROTO_EV_FRAME, PROTO_EV_BAD_CRC } proto_event_t;

typedef struct {
    /* The fields every byte touches come first: the AVR reaches the first 64 bytes of a
     * struct in one instruction. */
    uint8_t n;
    uint8_t consume;
    uint8_t settled; /* buf holds a frame's beginning, or nothing: push checks one byte */
    uint8_t crc_end; /* crc covers buf[PROTO_CRC_START .. crc_end - 1] */
    uint16_t crc;    /* computed as the bytes arrive, not all at the frame's end */
    uint8_t stalled;
    uint8_t max_payload;
    /* One frame is enough: a false candidate holds at most PROTO_MAX_FRAME bytes, and a
     * real frame it swallowed lies inside them. */
    uint8_t buf[PROTO_MAX_FRAME];
    proto_stats_t stats;
} proto_decoder_t;

void proto_dec_init(proto_decoder_t *d, uint8_t max_payload);
/* The slow path of proto_dec_push. */
uint8_t proto_dec_push_held(proto_decoder_t *d, uint8_t byte);

/* Returns 0 if proto_dec_next would return PROTO_EV_NONE without changing anything (the
 * byte continues a frame's beginning); otherwise call proto_dec_next until it does.
 * Inline: it runs for every byte received, 10 us apart at 1 Mbaud. */
static inline uint8_t proto_dec_push(proto_decoder_t *d, uint8_t byte)
{
    uint8_t n = d->n;
    uint8_t need;
    /* The bytes held begin a frame (proto_dec_next left them so), fewer than it needs,
     * so the new one fits: only it needs looking at. The rest is proto_dec_next's. */
    if (!d->settled) {
        return proto_dec_push_held(d, byte);
    }
    d->buf[n++] = byte;
    d->n = n;
    if (n == 1) {
        return byte != PROTO_SYNC0;
    }
    if (n == 2) {
        return byte != PROTO_SYNC1;
    }
    if (n == 3 && byte > d->max_payload) {
        return 1;
    }
    need = (uint8_t)(d->buf[2] + PROTO_OVERHEAD);
    if (n <= need - PROTO_CRC_LEN) {
        d->crc = proto_crc_step(d->crc, byte);
        d->crc_end = n;
    }
    return n >= need;
}

/* PROTO_EV_FRAME fills *out; PROTO_EV_BAD_CRC fills out->seq/type (untrusted), len 0. */
proto_event_t proto_dec_next(proto_decoder_t *d, proto_frame_t *out);
/* The inter-byte timeout expired: what is held back is garbage; drain with next(). */
void proto_dec_stall(proto_decoder_t *d);
uint8_t proto_dec_pending(const proto_decoder_t *d);

#endif
