/* Framing for the prctl serial bridge; see protocol.h and ../PROTOCOL.md. */
#include "protocol.h"

#include <string.h>

uint16_t proto_crc16_update(uint16_t crc, uint8_t byte)
{
    /* Byte-at-a-time form of poly 0x1021 without a 512-byte table: flash matters more
     * than the few cycles on a 16 MHz AVR handling one short frame per 10 ms. */
    uint8_t x = (uint8_t)((crc >> 8) ^ byte);
    x ^= (uint8_t)(x >> 4);
    return (uint16_t)((crc << 8) ^ ((uint16_t)x << 12) ^ ((uint16_t)x << 5) ^ x);
}

uint16_t proto_crc16(const uint8_t *data, size_t len)
{
    uint16_t crc = 0xFFFFu;
    size_t i;
    for (i = 0; i < len; i++) {
        crc = proto_crc16_update(crc, data[i]);
    }
    return crc;
}

void proto_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}

void proto_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)(v >> 24);
}

uint16_t proto_get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | ((uint16_t)p[1] << 8));
}

uint8_t proto_encode_frame(uint8_t *out, uint8_t seq, uint8_t type, const uint8_t *payload,
                           uint8_t len)
{
    uint16_t crc;
    if (len > PROTO_MAX_PAYLOAD) {
        return 0;
    }
    out[0] = PROTO_SYNC0;
    out[1] = PROTO_SYNC1;
    out[2] = len;
    out[3] = seq;
    out[4] = type;
    if (len) {
        memcpy(out + PROTO_HEADER_LEN, payload, len);
    }
    crc = proto_crc16(out + 2, (size_t)len + 3u);
    out[PROTO_HEADER_LEN + len] = (uint8_t)(crc >> 8);
    out[PROTO_HEADER_LEN + len + 1] = (uint8_t)(crc & 0xFFu);
    return (uint8_t)(len + PROTO_OVERHEAD);
}

void proto_dec_init(proto_decoder_t *d, uint8_t max_payload)
{
    memset(d, 0, sizeof *d);
    d->max_payload = max_payload > PROTO_MAX_PAYLOAD ? PROTO_MAX_PAYLOAD : max_payload;
}

static void drop(proto_decoder_t *d, uint8_t k)
{
    memmove(d->buf, d->buf + k, (size_t)(d->n - k));
    d->n = (uint8_t)(d->n - k);
}

static void discard_one(proto_decoder_t *d)
{
    drop(d, 1);
    d->stats.discarded_bytes++;
}

void proto_dec_push(proto_decoder_t *d, uint8_t byte)
{
    if (d->consume) {
        drop(d, d->consume);
        d->consume = 0;
    }
    if (d->n >= sizeof d->buf) {
        /* Only if the caller skipped proto_dec_next: lose the oldest byte, not memory. */
        discard_one(d);
    }
    d->buf[d->n++] = byte;
}

void proto_dec_stall(proto_decoder_t *d)
{
    d->stalled = 1;
}

uint8_t proto_dec_pending(const proto_decoder_t *d)
{
    return (uint8_t)(d->n - d->consume);
}

proto_event_t proto_dec_next(proto_decoder_t *d, proto_frame_t *out)
{
    if (d->consume) {
        drop(d, d->consume);
        d->consume = 0;
    }
    while (d->n > 0) {
        uint8_t len;
        uint8_t need;
        uint16_t crc;
        if (d->buf[0] != PROTO_SYNC0 || (d->n >= 2 && d->buf[1] != PROTO_SYNC1)) {
            discard_one(d);
            continue;
        }
        if (d->n < 3) {
            if (!d->stalled) {
                break;
            }
            discard_one(d);
            continue;
        }
        len = d->buf[2];
        if (len > d->max_payload) {
            d->stats.bad_length++;
            discard_one(d);
            continue;
        }
        need = (uint8_t)(len + PROTO_OVERHEAD);
        if (d->n < need) {
            if (!d->stalled) {
                break;
            }
            discard_one(d);
            continue;
        }
        crc = proto_crc16(d->buf + 2, (size_t)len + 3u);
        if (crc == (uint16_t)(((uint16_t)d->buf[need - 2] << 8) | d->buf[need - 1])) {
            d->stats.frames++;
            out->seq = d->buf[3];
            out->type = d->buf[4];
            out->len = len;
            out->payload = d->buf + PROTO_HEADER_LEN;
            /* Dropped on the next call so that out->payload stays valid until then. */
            d->consume = need;
            return PROTO_EV_FRAME;
        }
        d->stats.bad_crc++;
        out->seq = d->buf[3];
        out->type = d->buf[4];
        out->len = 0;
        out->payload = NULL;
        /* Only the first byte: a real frame may start inside the failed candidate. */
        discard_one(d);
        return PROTO_EV_BAD_CRC;
    }
    if (d->n == 0) {
        d->stalled = 0;
    }
    return PROTO_EV_NONE;
}
