/*
 * prctl serial bridge for an ATmega328P at 16 MHz (Arduino Uno/Nano): USB serial to
 * an MCP4922 dual 12-bit DAC and four ADC inputs. Wiring: WIRING.md. Protocol:
 * ../PROTOCOL.md. Everything here is the hardware; the behaviour is in device.c.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>
#include <stdint.h>
#include <util/atomic.h>

#ifndef BAUD
#define BAUD 1000000UL
#endif
/* 115200 is 2.1 % off at 16 MHz; allow it for the fallback build, 1 Mbaud is exact. */
#define BAUD_TOL 3
#include <util/setbaud.h>

#include "device.h"

/* Port B: SPI to the MCP4922. SS (PB2) must be an output for the SPI to stay master,
 * so it doubles as chip select. */
#define PIN_LDAC PB1 /* D9 */
#define PIN_CS PB2   /* D10 */
#define PIN_MOSI PB3 /* D11 */
#define PIN_SCK PB5  /* D13 */
/* D7: high once the DAC holds 0 V after reset; for the amplifier's enable chain. */
#define PIN_READY PD7

/* MCP4922 command nibble: channel, unbuffered VREF, gain 1x, output active. */
#define MCP4922_A 0x3000u
#define MCP4922_B 0xB000u

#define RX_SIZE 128u /* power of two: 1.28 ms of bytes at 1 Mbaud */
/* Power of two, for a reply in the making (PROTOCOL.md's longest is 35 bytes): hw_tx
 * returns at once and the UART's interrupt sends, so the A/D converts meanwhile. */
#define TX_SIZE 64u

static volatile uint8_t rx_buf[RX_SIZE];
static volatile uint8_t tx_buf[TX_SIZE];
static volatile uint8_t tx_head;
static volatile uint8_t tx_tail;
static volatile uint8_t rx_head;
static volatile uint8_t rx_tail;
static volatile uint8_t rx_lost;
static volatile uint32_t ms_count;

/* A bootloader or a watchdog reset can leave the hardware watchdog running with its
 * shortest timeout, which would reset us again before main(); stop it first thing. */
uint8_t mcusr_at_reset __attribute__((section(".noinit")));
void early_wdt_off(void) __attribute__((naked, used, section(".init3")));
void early_wdt_off(void)
{
    mcusr_at_reset = MCUSR;
    MCUSR = 0;
    wdt_disable();
}

ISR(USART_RX_vect)
{
    /* Status before data: reading UDR0 clears the error flags. */
    uint8_t st = UCSR0A;
    uint8_t c = UDR0;
    uint8_t next = (uint8_t)((rx_head + 1u) & (RX_SIZE - 1u));
    if (st & (_BV(FE0) | _BV(DOR0))) {
        rx_lost = 1;
    }
    if (next == rx_tail) {
        rx_lost = 1;
        return;
    }
    rx_buf[rx_head] = c;
    rx_head = next;
}

ISR(USART_UDRE_vect)
{
    uint8_t t = tx_tail;
    if (t == tx_head) {
        UCSR0B &= (uint8_t)~_BV(UDRIE0); /* all sent */
        return;
    }
    UDR0 = tx_buf[t];
    tx_tail = (uint8_t)((t + 1u) & (TX_SIZE - 1u));
}

ISR(TIMER1_COMPA_vect)
{
    ms_count++;
}

static uint32_t ms_now(void)
{
    uint32_t m;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
    {
        m = ms_count;
    }
    return m;
}

uint32_t hw_micros(void)
{
    uint32_t m;
    uint16_t t;
    uint8_t pending;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
    {
        m = ms_count;
        t = TCNT1;
        pending = (uint8_t)(TIFR1 & _BV(OCF1A));
    }
    /* The compare matched after interrupts went off: TCNT1 has restarted from 0 but
     * ms_count is one behind. A large t means it was read just before the match. */
    if (pending && t < 1000u) {
        m++;
    }
    /* Wraps at 2**32 us exactly as the protocol says, since 1000 * 2**32 = 0 mod 2**32. */
    return m * 1000u + (uint32_t)(t >> 1);
}

static void spi_word(uint16_t w)
{
    PORTB &= (uint8_t)~_BV(PIN_CS);
    SPDR = (uint8_t)(w >> 8);
    while (!(SPSR & _BV(SPIF))) {
    }
    SPDR = (uint8_t)(w & 0xFFu);
    while (!(SPSR & _BV(SPIF))) {
    }
    PORTB |= _BV(PIN_CS);
}

void hw_dac_write(uint16_t ao0, uint16_t ao1)
{
    spi_word((uint16_t)(MCP4922_A | (ao0 & 0x0FFFu)));
    spi_word((uint16_t)(MCP4922_B | (ao1 & 0x0FFFu)));
    /* Both channels latch on one LDAC pulse, so theta and xoa change together. */
    PORTB &= (uint8_t)~_BV(PIN_LDAC);
    __asm__ __volatile__("nop\n\tnop\n\t");
    PORTB |= _BV(PIN_LDAC);
}

static void adc_start(uint8_t channel)
{
    /* REFS1:0 = 00, the external AREF: selecting AVcc with a reference on AREF would
     * short the two. */
    ADMUX = (uint8_t)(channel & 0x07u);
    ADCSRA |= _BV(ADSC);
}

void hw_adc_start(void)
{
    adc_start(0);
}

uint16_t hw_adc_read(uint8_t channel)
{
    uint16_t code;
    while (ADCSRA & _BV(ADSC)) {
    }
    code = ADC;
    /* The next channel's conversion starts as soon as this one ends, before the result
     * is even handled: four take 4 x 104 us, not that plus the work between them. */
    if (channel + 1u < DEVICE_AI_CHANNELS) {
        adc_start((uint8_t)(channel + 1u));
    }
    return code;
}

void hw_tx(const uint8_t *data, uint8_t len)
{
    uint8_t i;
    for (i = 0; i < len; i++) {
        uint8_t head = tx_head;
        uint8_t next = (uint8_t)((head + 1u) & (TX_SIZE - 1u));
        while (next == tx_tail) {
            /* full: the interrupt makes room */
        }
        tx_buf[head] = data[i];
        tx_head = next;
    }
    UCSR0B |= _BV(UDRIE0);
}

static void hw_init(void)
{
    /* DAC first: its outputs, not ours, are what the amplifier sees. */
    PORTB |= _BV(PIN_CS) | _BV(PIN_LDAC);
    DDRB |= _BV(PIN_CS) | _BV(PIN_LDAC) | _BV(PIN_MOSI) | _BV(PIN_SCK);
    SPCR = _BV(SPE) | _BV(MSTR); /* mode 0, MSB first */
    SPSR = _BV(SPI2X);           /* F_CPU / 2 = 8 MHz; the MCP4922 takes 20 */

    /* Timer1 CTC at F_CPU / 8 = 2 MHz, TOP 1999: one compare per millisecond. Started
     * before the A/D's first conversion, so that the device's clock counts from reset. */
    TCCR1A = 0;
    TCCR1B = _BV(WGM12) | _BV(CS11);
    OCR1A = 1999u;
    TIMSK1 = _BV(OCIE1A);

    /* ADC clock F_CPU / 128 = 125 kHz, inside the 50..200 kHz for full 10-bit accuracy:
     * 104 us a conversion. */
    DIDR0 = 0x0Fu; /* no digital input buffers on ADC0..3: less noise, no leakage */
    ADMUX = 0;
    ADCSRA = _BV(ADEN) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
    adc_start(0); /* the first conversion after ADEN takes 25 ADC cycles: not in a reply */
    while (ADCSRA & _BV(ADSC)) {
    }

    UBRR0H = UBRRH_VALUE;
    UBRR0L = UBRRL_VALUE;
#if USE_2X
    UCSR0A |= _BV(U2X0);
#else
    UCSR0A &= (uint8_t)~_BV(U2X0);
#endif
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

int main(void)
{
    static device_t dev;
    uint32_t polled = 0;

    hw_init();
    device_init(&dev, 0);
    DDRD |= _BV(PIN_READY);
    PORTD |= _BV(PIN_READY);
    sei();
    /* Backstop for a firmware hang: a reset re-runs device_init, which writes 0 V.
     * The main loop turns in well under a millisecond, so 30 ms never fires in use. */
    wdt_enable(WDTO_30MS);

    for (;;) {
        /* Bounded, so that a flood of garbage cannot keep device_poll, and with it the
         * output watchdog, from running. */
        uint8_t budget = 32;
        uint32_t now = ms_now();
        wdt_reset();
        while (budget-- && rx_tail != rx_head) {
            uint8_t c = rx_buf[rx_tail];
            rx_tail = (uint8_t)((rx_tail + 1u) & (RX_SIZE - 1u));
            device_rx(&dev, c, now);
        }
        if (rx_lost) {
            rx_lost = 0; /* one report stands for any lost meanwhile */
            device_rx_lost(&dev);
        }
        /* Its timeouts count whole ticks: once a tick is enough, and a turn of this loop
         * stays short enough to keep up with bytes 10 us apart. */
        if (now != polled) {
            polled = now;
            device_poll(&dev, now);
        }
    }
}
