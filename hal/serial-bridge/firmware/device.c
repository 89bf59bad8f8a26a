/* The bridge's behaviour; see device.h and ../PROTOCOL.md. */
#include "device.h"

#include <string.h>

/* C99 has no static_assert: a negative array size stops the build instead. */
typedef char device_id_fits_hello[(sizeof DEVICE_ID - 1u) <= 32u ? 1 : -1];

/* A reply goes out as it is made, its CRC computed on the way (the bytes proto_encode_frame
 * would make): the header leaves while the A/D converts, so that the wire, not the
 * device, sets the exchange's time (PROTOCOL.md, Link). */
typedef struct {
    uint16_t crc;
} reply_t;

static void reply_put(reply_t *r, const uint8_t *data, uint8_t len)
{
    uint8_t i;
    hw_tx(data, len); /* on the wire while the CRC takes them in */
    for (i = 0; i < len; i++) {
        r->crc = proto_crc_step(r->crc, data[i]);
    }
}

static void reply_begin(reply_t *r, uint8_t seq, uint8_t type, uint8_t len)
{
    uint8_t h[PROTO_HEADER_LEN];
    h[0] = PROTO_SYNC0;
    h[1] = PROTO_SYNC1;
    h[2] = len;
    h[3] = seq;
    h[4] = type;
    hw_tx(h, PROTO_CRC_START);
    r->crc = 0xFFFFu;
    reply_put(r, h + PROTO_CRC_START, PROTO_HEADER_LEN - PROTO_CRC_START);
}

static void reply_end(const reply_t *r)
{
    uint8_t c[PROTO_CRC_LEN];
    c[0] = (uint8_t)(r->crc >> 8);
    c[1] = (uint8_t)(r->crc & 0xFFu);
    hw_tx(c, PROTO_CRC_LEN);
}

static void send(uint8_t seq, uint8_t type, const uint8_t *payload, uint8_t len)
{
    reply_t r;
    reply_begin(&r, seq, type, len);
    reply_put(&r, payload, len);
    reply_end(&r);
}

static void send_error(uint8_t seq, uint8_t code, uint8_t request_type)
{
    uint8_t p[2];
    p[0] = code;
    p[1] = request_type;
    send(seq, MSG_ERROR, p, 2);
}

static void outputs_zero(device_t *d)
{
    hw_dac_write(DEVICE_AO_ZERO_CODE, DEVICE_AO_ZERO_CODE);
    d->armed = 0;
#if PROTO_VERSION >= 2
    /* A table stopped for any reason cannot resume: the host starts again from 0. */
    memset(&d->pace, 0, sizeof d->pace);
#endif
}

static uint8_t take_status(device_t *d)
{
    uint8_t s = d->latched;
    if (d->dec.stats.discarded_bytes != d->discarded_reported) {
        s |= STATUS_RX_DISCARDED;
        d->discarded_reported = d->dec.stats.discarded_bytes;
    }
    d->latched = 0;
    return s;
}

static void put_i16(uint8_t *p, int16_t v)
{
    proto_put_u16(p, (uint16_t)v);
}

#if PROTO_VERSION >= 2
static uint8_t pace_queue(device_t *d, const proto_frame_t *f)
{
    pace_t *q = &d->pace;
    uint8_t n;
    uint8_t k;
    uint8_t p[4];
    if (f->len < 6u || (f->len - 2u) % 4u != 0u) {
        send_error(f->seq, ERR_BAD_LENGTH, f->type);
        return 0;
    }
    n = (uint8_t)((f->len - 2u) / 4u);
    /* Only the next entries, only room for them, only codes in range: all or nothing. */
    if (proto_get_u16(f->payload) != q->queued || n > PACE_QUEUE_LEN - q->q_count ||
        (uint32_t)q->queued + n > 0xFFFFu) {
        send_error(f->seq, ERR_BAD_VALUE, f->type);
        return 0;
    }
    for (k = 0; k < 2u * n; k++) {
        if (proto_get_u16(f->payload + 2u + 2u * k) > DEVICE_AO_FULL_CODE) {
            send_error(f->seq, ERR_BAD_VALUE, f->type);
            return 0;
        }
    }
    for (k = 0; k < n; k++) {
        uint8_t slot = (uint8_t)((q->q_head + q->q_count) % PACE_QUEUE_LEN);
        q->queue[slot][0] = proto_get_u16(f->payload + 2u + 4u * k);
        q->queue[slot][1] = proto_get_u16(f->payload + 4u + 4u * k);
        q->q_count++;
    }
    q->queued = (uint16_t)(q->queued + n);
    proto_put_u16(p, q->queued);
    p[2] = (uint8_t)(PACE_QUEUE_LEN - q->q_count);
    p[3] = take_status(d);
    send(f->seq, MSG_PACE_QUEUE | MSG_REPLY_BIT, p, 4);
    return 1;
}

static uint8_t pace_start(device_t *d, const proto_frame_t *f, uint32_t now_ms)
{
    pace_t *q = &d->pace;
    uint16_t period, length;
    uint8_t p[2];
    if (f->len != 4u) {
        send_error(f->seq, ERR_BAD_LENGTH, f->type);
        return 0;
    }
    period = proto_get_u16(f->payload);
    length = proto_get_u16(f->payload + 2);
    if (q->playing || period == 0 || period > PROTO_MAX_WATCHDOG_MS || length == 0 ||
        q->q_count == 0) {
        send_error(f->seq, ERR_BAD_VALUE, f->type);
        return 0;
    }
    q->period_ms = period;
    q->length = length;
    q->next_ms = now_ms + 1u; /* the first entry on the next tick */
    q->playing = 1;
    d->armed = 1;
    p[0] = PACE_QUEUE_LEN;
    p[1] = PACE_ROWS_LEN;
    send(f->seq, MSG_PACE_START | MSG_REPLY_BIT, p, 2);
    return 1;
}

static uint8_t pace_rows(device_t *d, const proto_frame_t *f)
{
    pace_t *q = &d->pace;
    uint8_t p[2 + PACE_MAX_ROWS_PER_REPLY * PACE_ROW_BYTES];
    uint8_t n, k, c;
    if (f->len != 1u) {
        send_error(f->seq, ERR_BAD_LENGTH, f->type);
        return 0;
    }
    if (f->payload[0] == 0 || f->payload[0] > PACE_MAX_ROWS_PER_REPLY) {
        send_error(f->seq, ERR_BAD_VALUE, f->type);
        return 0;
    }
    n = q->r_count < f->payload[0] ? q->r_count : f->payload[0];
    p[0] = take_status(d);
    p[1] = n;
    for (k = 0; k < n; k++) {
        const pace_row_t *r = &q->rows[q->r_head];
        uint8_t *o = p + 2u + PACE_ROW_BYTES * k;
        proto_put_u16(o, r->index);
        proto_put_u32(o + 2, r->t_us);
        for (c = 0; c < DEVICE_AI_CHANNELS; c++) {
            proto_put_u16(o + 6u + 2u * c, r->ai[c]);
        }
        q->r_head = (uint8_t)((q->r_head + 1u) % PACE_ROWS_LEN);
        q->r_count--;
    }
    send(f->seq, MSG_PACE_ROWS | MSG_REPLY_BIT, p, (uint8_t)(2u + PACE_ROW_BYTES * n));
    return 1;
}

/* One period: sample, then apply the next entry, as an EXCHANGE does. */
static void pace_tick(device_t *d)
{
    pace_t *q = &d->pace;
    pace_row_t *r;
    uint8_t c;
    if (q->q_count == 0) {
        outputs_zero(d); /* the host fell behind: a table played with holes is not it */
        d->latched |= STATUS_UNDERRUN;
        return;
    }
    q->next_ms += q->period_ms;
    if (q->r_count == PACE_ROWS_LEN) {
        q->r_head = (uint8_t)((q->r_head + 1u) % PACE_ROWS_LEN);
        q->r_count--;
        d->latched |= STATUS_ROWS_LOST;
    }
    r = &q->rows[(q->r_head + q->r_count) % PACE_ROWS_LEN];
    q->r_count++;
    r->index = q->played;
    r->t_us = hw_micros();
    hw_adc_start();
    for (c = 0; c < DEVICE_AI_CHANNELS; c++) {
        r->ai[c] = hw_adc_read(c);
    }
    hw_dac_write(q->queue[q->q_head][0], q->queue[q->q_head][1]);
    q->q_head = (uint8_t)((q->q_head + 1u) % PACE_QUEUE_LEN);
    q->q_count--;
    q->played++;
    if (q->played == q->length) {
        q->playing = 0; /* the table's end: its last entry holds until ZERO */
    }
}
#endif

/* Returns 1 if the request was accepted (answered with its own reply, not ERROR). */
static uint8_t handle(device_t *d, const proto_frame_t *f, uint32_t now_ms)
{
    uint8_t p[PROTO_MAX_PAYLOAD];
    uint8_t i;
    switch (f->type) {
    case MSG_HELLO: {
        const uint8_t id_len = (uint8_t)(sizeof DEVICE_ID - 1u);
        if (f->len != 0) {
            send_error(f->seq, ERR_BAD_LENGTH, f->type);
            return 0;
        }
        p[0] = PROTO_VERSION;
        p[1] = DEVICE_AI_CHANNELS;
        p[2] = DEVICE_AO_CHANNELS;
        p[3] = DEVICE_AI_BITS;
        p[4] = DEVICE_AO_BITS;
        put_i16(p + 5, DEVICE_AI_MIN_MV);
        put_i16(p + 7, DEVICE_AI_MAX_MV);
        put_i16(p + 9, DEVICE_AO_MIN_MV);
        put_i16(p + 11, DEVICE_AO_MAX_MV);
        proto_put_u16(p + 13, d->watchdog_ms);
        memcpy(p + 15, DEVICE_ID, id_len);
        /* A new session: flags from before it would only mislead the new host. */
        (void)take_status(d);
        send(f->seq, MSG_HELLO | MSG_REPLY_BIT, p, (uint8_t)(15u + id_len));
        return 1;
    }
    case MSG_EXCHANGE: {
        uint16_t code[DEVICE_AO_CHANNELS];
        uint8_t status = 0;
        uint8_t tail[5];
        reply_t r;
        if (f->len != 2u * DEVICE_AO_CHANNELS) {
            send_error(f->seq, ERR_BAD_LENGTH, f->type);
            return 0;
        }
        /* Sample before writing: the reply is the world as the request found it, so
         * the loop-back inputs never catch the outputs mid-step. The conversions start
         * first; the rest is done while they run, and each code leaves once converted. */
        proto_put_u32(tail, hw_micros());
        hw_adc_start();
        for (i = 0; i < DEVICE_AO_CHANNELS; i++) {
            code[i] = proto_get_u16(f->payload + 2u * i);
            if (code[i] > DEVICE_AO_FULL_CODE) {
                code[i] = DEVICE_AO_FULL_CODE;
                status |= STATUS_OUTPUT_CLAMPED;
            }
        }
        tail[4] = (uint8_t)(status | take_status(d));
        reply_begin(&r, f->seq, MSG_EXCHANGE | MSG_REPLY_BIT,
                    (uint8_t)(2u * DEVICE_AI_CHANNELS + sizeof tail));
        for (i = 0; i < DEVICE_AI_CHANNELS; i++) {
            proto_put_u16(p, hw_adc_read(i));
            reply_put(&r, p, 2);
        }
        hw_dac_write(code[0], code[1]);
        d->armed = 1;
        reply_put(&r, tail, sizeof tail);
        reply_end(&r);
        return 1;
    }
    case MSG_ZERO:
        if (f->len != 0) {
            send_error(f->seq, ERR_BAD_LENGTH, f->type);
            return 0;
        }
        outputs_zero(d);
        p[0] = take_status(d);
        send(f->seq, MSG_ZERO | MSG_REPLY_BIT, p, 1);
        return 1;
    case MSG_SET_WATCHDOG: {
        uint16_t ms;
        if (f->len != 2) {
            send_error(f->seq, ERR_BAD_LENGTH, f->type);
            return 0;
        }
        ms = proto_get_u16(f->payload);
        if (ms == 0 || ms > PROTO_MAX_WATCHDOG_MS) {
            send_error(f->seq, ERR_BAD_VALUE, f->type);
            return 0;
        }
        d->watchdog_ms = ms;
        proto_put_u16(p, ms);
        send(f->seq, MSG_SET_WATCHDOG | MSG_REPLY_BIT, p, 2);
        return 1;
    }
#if PROTO_VERSION >= 2
    case MSG_PACE_QUEUE:
        return pace_queue(d, f);
    case MSG_PACE_START:
        return pace_start(d, f, now_ms);
    case MSG_PACE_ROWS:
        return pace_rows(d, f);
#endif
    default:
        (void)now_ms;
        send_error(f->seq, ERR_UNKNOWN_TYPE, f->type);
        return 0;
    }
}

static void drain(device_t *d, uint32_t now_ms)
{
    proto_frame_t f;
    proto_event_t ev;
    while ((ev = proto_dec_next(&d->dec, &f)) != PROTO_EV_NONE) {
        if (ev == PROTO_EV_BAD_CRC) {
            /* One report per burst: noise full of false syncs must not flood the host. */
            if (d->crc_error_due) {
                d->crc_error_due = 0;
                send_error(f.seq, ERR_BAD_CRC, f.type);
            }
            continue;
        }
        d->crc_error_due = 1;
        /* Only accepted requests feed the watchdog: a host stuck sending malformed
         * frames is as good as a silent one. */
        if (handle(d, &f, now_ms)) {
            d->last_accept_ms = now_ms;
        }
    }
}

void device_init(device_t *d, uint32_t now_ms)
{
    memset(d, 0, sizeof *d);
    proto_dec_init(&d->dec, PROTO_MAX_PAYLOAD);
    d->watchdog_ms = PROTO_DEFAULT_WATCHDOG_MS;
    d->crc_error_due = 1;
    d->last_rx_ms = now_ms;
    d->last_accept_ms = now_ms;
    outputs_zero(d);
}

void device_rx(device_t *d, uint8_t byte, uint32_t now_ms)
{
    d->last_rx_ms = now_ms;
    /* Most bytes only continue a frame: nothing to drain. */
    if (proto_dec_push(&d->dec, byte)) {
        drain(d, now_ms);
    }
}

void device_poll(device_t *d, uint32_t now_ms)
{
    /* Strictly greater: on a 1 ms tick that guarantees at least the full timeout. */
    if (proto_dec_pending(&d->dec) &&
        (uint32_t)(now_ms - d->last_rx_ms) > PROTO_INTER_BYTE_TIMEOUT_MS) {
        proto_dec_stall(&d->dec);
        drain(d, now_ms);
    }
    if (d->armed && (uint32_t)(now_ms - d->last_accept_ms) > d->watchdog_ms) {
        outputs_zero(d);
        d->latched |= STATUS_WATCHDOG_TRIPPED;
    }
#if PROTO_VERSION >= 2
    if (d->pace.playing && (int32_t)(now_ms - d->pace.next_ms) >= 0) {
        pace_tick(d);
    }
#endif
}

void device_rx_lost(device_t *d)
{
    d->latched |= STATUS_RX_DISCARDED;
}
