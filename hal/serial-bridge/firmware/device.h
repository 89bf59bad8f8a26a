/*
 * The bridge's behaviour (../PROTOCOL.md): requests, replies, output clamping and the
 * output watchdog. Portable: the hardware is reached only through the hw_* functions,
 * which main.c implements for the ATmega328P and host_test.c stubs on a PC.
 */
#ifndef PRCTL_DEVICE_H
#define PRCTL_DEVICE_H

#include <stdint.h>

#include "protocol.h"

#define DEVICE_AI_CHANNELS 4u
#define DEVICE_AO_CHANNELS 2u
/* The ATmega's ADC is 10-bit: reported as such rather than scaled to 12 bits, which
 * would claim resolution the converter does not have. */
#define DEVICE_AI_BITS 10u
#define DEVICE_AO_BITS 12u
/* The input network maps +-5.12 V onto the ADC's 0..4.096 V (WIRING.md): the headroom
 * past +-5 V lets the host tell a pot at its end stop from one beyond it. */
#define DEVICE_AI_MIN_MV (-5120)
#define DEVICE_AI_MAX_MV 5120
#define DEVICE_AO_MIN_MV (-5000)
#define DEVICE_AO_MAX_MV 5000
#define DEVICE_AO_FULL_CODE ((1u << DEVICE_AO_BITS) - 1u)
/* 0 V: the exact value 2047.5 rounds half up to 2048, as the Python codec does. */
#define DEVICE_AO_ZERO_CODE                                                              \
    ((uint16_t)(((uint32_t)(-(DEVICE_AO_MIN_MV)) * DEVICE_AO_FULL_CODE * 2u +            \
                 (uint32_t)(DEVICE_AO_MAX_MV - DEVICE_AO_MIN_MV)) /                      \
                (2u * (uint32_t)(DEVICE_AO_MAX_MV - DEVICE_AO_MIN_MV))))
#ifndef DEVICE_ID
#define DEVICE_ID "prctl-avr/1.0"
#endif

/* Supplied by the platform. */
void hw_dac_write(uint16_t ao0, uint16_t ao1); /* both outputs change together */
void hw_adc_start(void);               /* channel 0's conversion, for the reads to follow */
uint16_t hw_adc_read(uint8_t channel); /* after hw_adc_start, in order 0, 1, ... */
uint32_t hw_micros(void);
void hw_tx(const uint8_t *data, uint8_t len);

#if PROTO_VERSION >= 2
/* Sizes: 64 entries are 640 ms of a 100 Hz table, three times the lead a host keeps;
 * 32 rows are 320 ms. 256 + 448 bytes of the 2 KiB. */
#define PACE_QUEUE_LEN 64u
#define PACE_ROWS_LEN 32u
#define PACE_MAX_ENTRIES_PER_QUEUE 15u /* (64 - 2) / 4 */
#define PACE_MAX_ROWS_PER_REPLY 4u     /* 2 + 4 x 14 bytes */
#define PACE_ROW_BYTES 14u

typedef struct {
    uint16_t index;
    uint32_t t_us;
    uint16_t ai[DEVICE_AI_CHANNELS];
} pace_row_t;

typedef struct {
    uint16_t queue[PACE_QUEUE_LEN][DEVICE_AO_CHANNELS];
    pace_row_t rows[PACE_ROWS_LEN];
    uint16_t queued; /* index of the next entry the host may queue */
    uint16_t played; /* index of the next entry to play */
    uint16_t length; /* the table's entries */
    uint16_t period_ms;
    uint32_t next_ms; /* when the next entry plays */
    uint8_t q_head, q_count;
    uint8_t r_head, r_count;
    uint8_t playing;
} pace_t;
#endif

typedef struct {
    uint32_t last_rx_ms;
    uint32_t last_accept_ms;
    uint32_t discarded_reported;
    uint16_t watchdog_ms;
    uint8_t armed;   /* outputs are the host's, so the watchdog guards them */
    uint8_t latched; /* status bits not yet reported */
    uint8_t crc_error_due;
    proto_decoder_t dec; /* its hot fields stay within the AVR's short reach */
#if PROTO_VERSION >= 2
    pace_t pace;
#endif
} device_t;

/* Writes 0 V to both outputs first thing. */
void device_init(device_t *d, uint32_t now_ms);
/* One received byte; may send replies through hw_tx. */
void device_rx(device_t *d, uint8_t byte, uint32_t now_ms);
/* Call at least once per millisecond tick: inter-byte timeout, output watchdog and, in
 * version 2, the paced table's next entry when it is due. */
void device_poll(device_t *d, uint32_t now_ms);
/* Received bytes were lost before reaching device_rx (UART overrun, full buffer). */
void device_rx_lost(device_t *d);

#endif
