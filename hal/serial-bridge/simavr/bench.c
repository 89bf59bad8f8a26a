/*
 * Cycle counts of the firmware's portable code on the simulated ATmega328P: the CRC per
 * byte, decoding per received byte, and the last byte of a request (decode, handle,
 * encode the reply), with the hardware stubbed out so that only the code's own cycles
 * count. Each step sits between two GPIOR0 writes, which serial-bridge-sim logs with
 * their cycle (scripts/bench_simavr.py prints the differences).
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdint.h>

#include "device.h"

#define MARK(n) (GPIOR0 = (n))

void hw_dac_write(uint16_t ao0, uint16_t ao1)
{
    (void)ao0;
    (void)ao1;
}

void hw_adc_start(void)
{
}

uint16_t hw_adc_read(uint8_t channel)
{
    return (uint16_t)(512u + channel);
}

uint32_t hw_micros(void)
{
    return 1234567u;
}

void hw_tx(const uint8_t *data, uint8_t len)
{
    (void)data;
    (void)len;
}

/* PROTOCOL.md's exchange-request and hello-request. */
static const uint8_t exchange[] = {0xA5, 0x5A, 0x04, 0x01, 0x02, 0x00, 0x08, 0xFF, 0x0B, 0x2A, 0x1E};
static const uint8_t hello[] = {0xA5, 0x5A, 0x00, 0x00, 0x01, 0xDC, 0xBD};

static void feed(device_t *d, const uint8_t *bytes, uint8_t n, uint8_t mark)
{
    uint8_t i;
    for (i = 0; i + 1u < n; i++) {
        device_rx(d, bytes[i], 1);
    }
    MARK(mark);
    device_rx(d, bytes[n - 1u], 1);
    MARK(mark + 1u);
}

int main(void)
{
    static device_t dev;
    static uint8_t block[64];
    volatile uint16_t crc;
    uint8_t i;

    for (i = 0; i < sizeof block; i++) {
        block[i] = (uint8_t)(i * 37u);
    }
    device_init(&dev, 0);
    MARK(1);
    crc = proto_crc16(block, sizeof block); /* mark 1 -> 2: 64 bytes */
    MARK(2);
    (void)crc;
    feed(&dev, exchange, sizeof exchange, 3); /* 2 -> 3: 10 bytes; 3 -> 4: the last */
    feed(&dev, hello, sizeof hello, 5);       /* 4 -> 5: 6 bytes; 5 -> 6: the last */
    cli();
    sleep_enable();
    sleep_cpu(); /* simavr: interrupts off and asleep is the end */
    return 0;
}
