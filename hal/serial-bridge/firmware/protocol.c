/* Framing for the prctl serial bridge; see protocol.h and ../PROTOCOL.md. */
#include "protocol.h"

#include <string.h>

/* proto_crc_step's table: entry i is the CRC register after shifting i << 8 through
 * the polynomial 0x1021 eight times. */
const uint16_t proto_crc_table[256] PROTO_FLASH = {
    0x0000u, 0x1021u, 0x2042u, 0x3063u, 0x4084u, 0x50A5u, 0x60C6u, 0x70E7u,
    0x8108u, 0x9129u, 0xA14Au, 0xB16Bu, 0xC18Cu, 0xD1ADu, 0xE1CEu, 0xF1EFu,
    0x1231u, 0x0210u, 0x3273u, 0x2252u, 0x52B5u, 0x4294u, 0x72F7u, 0x62D6u,
    0x9339u, 0x8318u, 0xB37Bu, 0xA35Au, 0xD3BDu, 0xC39Cu, 0xF3FFu, 0xE3DEu,
    0x2462u, 0x3443u, 0x0420u, 0x1401u, 0x64E6u, 0x74C7u, 0x44A4u, 0x5485u,
    0xA56Au, 0xB54Bu, 0x8528u, 0x9509u, 0xE5EEu, 0xF5CFu, 0xC5ACu, 0xD58Du,
    0x3653u, 0x2672u, 0x1611u, 0x0630u, 0x76D7u, 0x66F6u, 0x5695u, 0x46B4u,
    0xB75Bu, 0xA77Au, 0x9719u, 0x8738u, 0xF7DFu, 0xE7FEu, 0xD79Du, 0xC7BCu,
    0x48C4u, 0x58E5u, 0x6886u, 0x78A7u, 0x0840u, 0x1861u, 0x2802u, 0x3823u,
    0xC9CCu, 0xD9EDu, 0xE98Eu, 0xF9AFu, 0x8948u, 0x9969u, 0xA90Au, 0xB92Bu,
    0x5AF5u, 0x4AD4u, 0x7AB7u, 0x6A96u, 0x1A71u, 0x0A50u, 0x3A33u, 0x2A12u,
    0xDBFDu, 0xCBDCu, 0xFBBFu, 0xEB9Eu, 0x9B79u, 0x8B58u, 0xBB3Bu, 0xAB1Au,
    0x6CA6u, 0x7C87u, 0x4CE4u, 0x5CC5u, 0x2C22u, 0x3C03u, 0x0C60u, 0x1C41u,
    0xEDAEu, 0xFD8Fu, 0xCDECu, 0xDDCDu, 0xAD2Au, 0xBD0Bu, 0x8D68u, 0x9D49u,
    0x7E97u, 0x6EB6u, 0x5ED5u, 0x4EF4u, 0x3E13u, 0x2E32u, 0x1E51u, 0x0E70u,
    0xFF9Fu, 0xEFBEu, 0xDFDDu, 0xCFFCu, 0xBF1Bu, 0xAF3Au, 0x9F59u, 0x8F78u,
    0x9188u, 0x81A9u, 0xB1CAu, 0xA1EBu, 0xD10Cu, 0xC12Du, 0xF14Eu, 0xE16Fu,
    0x1080u, 0x00A1u, 0x30C2u, 0x20E3u, 0x5004u, 0x4025u, 0x7046u, 0x6067u,
    0x83B9u, 0x9398u, 0xA3FBu, 0xB3DAu, 0xC33Du, 0xD31Cu, 0xE37Fu, 0xF35Eu,
    0x02B1u, 0x1290u, 0x22F3u, 0x32D2u, 0x4235u, 0x5214u, 0x6277u, 0x7256u,
    0xB5EAu, 0xA5CBu, 0x95A8u, 0x8589u, 0xF56Eu, 0xE54Fu, 0xD52Cu, 0xC50Du,
    0x34E2u, 0x24C3u, 0x14A0u, 0x0481u, 0x7466u, 0x6447u, 0x5424u, 0x4405u,
    0xA7DBu, 0xB7FAu, 0x8799u, 0x97B8u, 0xE75Fu, 0xF77Eu, 0xC71Du, 0xD73Cu,
    0x26D3u, 0x36F2u, 0x0691u, 0x16B0u, 0x6657u, 0x7676u, 0x4615u, 0x5634u,
    0xD94Cu, 0xC96Du, 0xF90Eu, 0xE92Fu, 0x99C8u, 0x89E9u, 0xB98Au, 0xA9ABu,
    0x5844u, 0x4865u, 0x7806u, 0x6827u, 0x18C0u, 0x08E1u, 0x3882u, 0x28A3u,
    0xCB7Du, 0xDB5Cu, 0xEB3Fu, 0xFB1Eu, 0x8BF9u, 0x9BD8u, 0xABBBu, 0xBB9Au,
    0x4A75u, 0x5A54u, 0x6A37u, 0x7A16u, 0x0AF1u, 0x1AD0u, 0x2AB3u, 0x3A92u,
    0xFD2Eu, 0xED0Fu, 0xDD6Cu, 0xCD4Du, 0xBDAAu, 0xAD8Bu, 0x9DE8u, 0x8DC9u,
    0x7C26u, 0x6C07u, 0x5C64u, 0x4C45u, 0x3CA2u, 0x2C83u, 0x1CE0u, 0x0CC1u,
    0xEF1Fu, 0xFF3Eu, 0xCF5Du, 0xDF7Cu, 0xAF9Bu, 0xBFBAu, 0x8FD9u, 0x9FF8u,
    0x6E17u, 0x7E36u, 0x4E55u, 0x5E74u, 0x2E93u, 0x3EB2u, 0x0ED1u, 0x1EF0u,
};

uint16_t proto_crc16(const uint8_t *data, size_t len)
{
    uint16_t crc = 0xFFFFu;
    size_t i;
    for (i = 0; i < len; i++) {
        crc = proto_crc_step(crc, data[i]);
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
    d->crc = 0xFFFFu;
    d->crc_end = PROTO_CRC_START;
    d->settled = 1;
}

static void drop(proto_decoder_t *d, uint8_t k)
{
    memmove(d->buf, d->buf + k, (size_t)(d->n - k));
    d->n = (uint8_t)(d->n - k);
    /* A new candidate starts at buf[0]: its CRC from the beginning. */
    d->crc = 0xFFFFu;
    d->crc_end = PROTO_CRC_START;
}

static void discard_one(proto_decoder_t *d)
{
    drop(d, 1);
    d->stats.discarded_bytes++;
}

/* The candidate's CRC over what is held of buf[2 .. end - 1]. */
static void crc_to(proto_decoder_t *d, uint8_t end)
{
    if (end > d->n) {
        end = d->n;
    }
    while (d->crc_end < end) {
        d->crc = proto_crc_step(d->crc, d->buf[d->crc_end++]);
    }
}

uint8_t proto_dec_push_held(proto_decoder_t *d, uint8_t byte)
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
    d->settled = 0;
    return 1;
}

void proto_dec_stall(proto_decoder_t *d)
{
    d->stalled = 1;
    d->settled = 0;
}

uint8_t proto_dec_pending(const proto_decoder_t *d)
{
    return (uint8_t)(d->n - d->consume);
}

proto_event_t proto_dec_next(proto_decoder_t *d, proto_frame_t *out)
{
    d->settled = 0;
    if (d->consume) {
        drop(d, d->consume);
        d->consume = 0;
    }
    while (d->n > 0) {
        uint8_t len;
        uint8_t need;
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
        crc_to(d, (uint8_t)(need - PROTO_CRC_LEN));
        if (d->n < need) {
            if (!d->stalled) {
                break;
            }
            discard_one(d);
            continue;
        }
        if (d->crc == (uint16_t)(((uint16_t)d->buf[need - 2] << 8) | d->buf[need - 1])) {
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
    /* What is held now begins a frame, or nothing is: proto_dec_push may go fast. */
    d->settled = (uint8_t)!d->stalled;
    return PROTO_EV_NONE;
}
