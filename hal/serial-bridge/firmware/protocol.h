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

#define PROTO_VERSION 1u
#define PROTO_SYNC0 0xA5u
#define PROTO_SYNC1 0x5Au
#define PROTO_HEADER_LEN 5u /* sync x2, length, sequence, type */
#define PROTO_CRC_LEN 2u
#define PROTO_OVERHEAD (PROTO_HEADER_LEN + PROTO_CRC_LEN)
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
    MSG_REPLY_BIT = 0x80,
    MSG_ERROR = 0xFF
};

enum { ERR_BAD_CRC = 0x01, ERR_BAD_LENGTH = 0x02, ERR_UNKNOWN_TYPE = 0x03, ERR_BAD_VALUE = 0x04 };

enum {
    STATUS_WATCHDOG_TRIPPED = 0x01,
    STATUS_OUTPUT_CLAMPED = 0x02,
    STATUS_RX_DISCARDED = 0x04
};

uint16_t proto_crc16_update(uint16_t crc, uint8_t byte);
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
    /* One frame is enough: a false candidate holds at most PROTO_MAX_FRAME bytes, and a
     * real frame it swallowed lies inside them. */
    uint8_t buf[PROTO_MAX_FRAME];
    uint8_t n;
    uint8_t consume;
    uint8_t stalled;
    uint8_t max_payload;
    proto_stats_t stats;
} proto_decoder_t;

void proto_dec_init(proto_decoder_t *d, uint8_t max_payload);
/* After each push, call proto_dec_next until it returns PROTO_EV_NONE. */
void proto_dec_push(proto_decoder_t *d, uint8_t byte);
/* PROTO_EV_FRAME fills *out; PROTO_EV_BAD_CRC fills out->seq/type (untrusted), len 0. */
proto_event_t proto_dec_next(proto_decoder_t *d, proto_frame_t *out);
/* The inter-byte timeout expired: what is held back is garbage; drain with next(). */
void proto_dec_stall(proto_decoder_t *d);
uint8_t proto_dec_pending(const proto_decoder_t *d);

#endif
