/*
 * The serial bridge's firmware on a simulated ATmega328P (simavr 1.6), wired as the rig
 * wires the real one: README.md in this folder says how, and why this way.
 *
 *   serial-bridge-sim [--trace] [--period-us N] FIRMWARE.elf LOG
 *
 * stdout/stdin are the plant's pipe: at power-on, at every /LDAC latch of new codes and
 * every control period of simulated time, "p T A B" (simulated microseconds, the
 * MCP4922's latched codes), answered on stdin by the four A/D pins' voltages in
 * microvolts; and once the firmware is up, "pty /dev/pts/N". LOG gets one line per latched D/A word ("T dac A B"), and with
 * --trace one per UART byte ("T rx XX" when its start bit begins, "T tx XX" when its
 * stop bit ends) and "T overrun" wherever the real UART would have lost a byte; a write
 * to GPIOR0 logs "T mark V CYCLE" (the benchmark's marks; the firmware writes none).
 * SIGTERM or SIGINT, or EOF on stdin, ends it with exit code 0.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <avr_adc.h>
#include <avr_ioport.h>
#include <avr_spi.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>

#include "mcp4922.h"

#define F_CPU 16000000u
#define AREF_MV 4096u
/* 8N1: simavr 1.6 counts a parity bit that 8N1 does not have (11 bits a byte). */
#define UART_BITS_PER_BYTE 10u
/* How far the simulation may run ahead of the wall clock before it sleeps, and how far
 * behind it may fall (stopped, starved of CPU) before it stops trying to catch up. */
#define LEAD_NS 100000LL
#define SLIP_NS 20000000LL
#define STEPS_PER_CHECK 1024
/* Bytes for the host go to the pty once the line has been idle this long, as a USB
 * bridge's latency timer hands them on: a reply then arrives whole, and a simulator
 * held up mid-reply by a busy machine cannot look like a silent line to the host
 * (whose receiver drops a frame after 2 ms of silence). The firmware's gaps within a
 * reply, while the A/D converts, are under 0.1 ms. */
#define FLUSH_IDLE_CYCLES (250u * (F_CPU / 1000000u))

static volatile sig_atomic_t stopping;
/* The plant's pipe: the program's stdout, which simavr's own messages must not reach. */
static FILE *plant_out;

typedef struct {
    avr_io_t io; /* first: simavr hands it back to board_reset */
    avr_t *avr;
    avr_uart_t *uart;
    avr_spi_t *spi;
    mcp4922_t dac;
    FILE *log;
    int trace;
    int pty;
    avr_irq_t *uart_in;
    avr_irq_t *adc[4];
    avr_cycle_count_t period_cycles;   /* the rig's control period */
    avr_cycle_count_t byte_cycles;     /* on the wire, at the baud the firmware set */
    uint8_t in[4096];
    size_t in_head, in_len;
    uint8_t tx_busy, tx_held, tx_shift, tx_udr;
    avr_cycle_count_t last_tx; /* when the last byte for the host left the UART */
    uint8_t out[4096];
    char plant_in[1024];
    size_t plant_len;
    unsigned plant_pending;
    uint16_t plant_codes[2]; /* the codes the plant last heard of */
    size_t out_len;
    unsigned long overruns, dropped_out;
} board_t;

static void on_signal(int sig)
{
    (void)sig;
    stopping = 1;
}

static double t_us(const avr_t *avr)
{
    return (double)avr->cycle * 1e6 / F_CPU;
}

static avr_io_t *find_io(avr_t *avr, const char *kind)
{
    avr_io_t *io;
    for (io = avr->io_port; io; io = io->next) {
        if (strcmp(io->kind, kind) == 0) {
            return io;
        }
    }
    fprintf(stderr, "serial-bridge-sim: no %s in simavr's atmega328p\n", kind);
    exit(2);
}

/* --- the plant, over the pipe ------------------------------------------------------ */

static void feed_adc(board_t *b, const long uv[4])
{
    int ch;
    for (ch = 0; ch < 4; ch++) {
        /* The ATmega's ADC (first transition at half an LSB): code = round(V / AREF * 1024).
         * simavr 1.6 computes mV * 1023 / AREF instead, so give it the millivolts that
         * yield that code. */
        long code = (uv[ch] * 1024L + (long)AREF_MV * 500L) / ((long)AREF_MV * 1000L);
        long mv;
        if (uv[ch] < 0 || code < 0) {
            code = 0;
        }
        if (code > 1023) {
            code = 1023;
        }
        mv = (code * (long)AREF_MV + 1022L) / 1023L;
        avr_raise_irq(b->adc[ch], (uint32_t)mv);
    }
}

/* A request names the latched codes; the answer is the four pins' microvolts. Periodic
 * requests are answered while the AVR runs on (the plant moves in whole periods; its
 * pots' answer a little later changes nothing), a new D/A word's before it does, so that
 * the loop-back channels read it at once. */
static void plant_ask(board_t *b)
{
    fprintf(plant_out, "p %.4f %u %u\n", t_us(b->avr), b->dac.out[0], b->dac.out[1]);
    fflush(plant_out);
    b->plant_pending++;
}

/* One answer from the plant if a whole line is in; with wait, until one is. */
static void plant_take(board_t *b, int wait)
{
    for (;;) {
        char *eol = memchr(b->plant_in, '\n', b->plant_len);
        ssize_t n;
        if (eol) {
            long uv[4];
            size_t used = (size_t)(eol - b->plant_in) + 1u;
            *eol = 0;
            if (sscanf(b->plant_in, "%ld %ld %ld %ld", &uv[0], &uv[1], &uv[2], &uv[3]) != 4) {
                fprintf(stderr, "serial-bridge-sim: bad plant line: %s\n", b->plant_in);
                exit(2);
            }
            memmove(b->plant_in, b->plant_in + used, b->plant_len - used);
            b->plant_len -= used;
            b->plant_pending--;
            feed_adc(b, uv);
            return;
        }
        if (!wait) {
            struct pollfd pfd = {.fd = STDIN_FILENO, .events = POLLIN};
            if (poll(&pfd, 1, 0) <= 0) {
                return;
            }
        }
        n = read(STDIN_FILENO, b->plant_in + b->plant_len, sizeof b->plant_in - b->plant_len);
        if (n <= 0) {
            stopping = 1; /* the plant's end is gone: so is the rig */
            b->plant_pending = 0;
            return;
        }
        b->plant_len += (size_t)n;
    }
}

static void plant_step(board_t *b)
{
    plant_ask(b);
    while (b->plant_pending && !stopping) {
        plant_take(b, 1);
    }
}

static avr_cycle_count_t plant_period(avr_t *avr, avr_cycle_count_t when, void *param)
{
    board_t *b = param;
    (void)avr;
    if (!b->plant_pending) {
        plant_ask(b);
    }
    return when + b->period_cycles;
}

static void on_latch(mcp4922_t *dac, void *param)
{
    board_t *b = param;
    fprintf(b->log, "%.4f dac %u %u\n", t_us(b->avr), dac->out[0], dac->out[1]);
    fflush(b->log);
    if (dac->out[0] != b->plant_codes[0] || dac->out[1] != b->plant_codes[1]) {
        b->plant_codes[0] = dac->out[0];
        b->plant_codes[1] = dac->out[1];
        plant_step(b);
    }
}

/* --- SPI: the byte time at the firmware's SPI clock, not simavr 1.6's fixed 100 us --- */

static unsigned spi_divider(board_t *b)
{
    static const unsigned div[4] = {4, 16, 64, 128};
    avr_t *avr = b->avr;
    unsigned d = div[avr_regbit_get(avr, b->spi->spr[0]) | (avr_regbit_get(avr, b->spi->spr[1]) << 1)];
    return avr_regbit_get(avr, b->spi->spr[2]) ? d / 2u : d; /* SPI2X */
}

static avr_cycle_count_t spi_done(avr_t *avr, avr_cycle_count_t when, void *param)
{
    board_t *b = param;
    (void)when;
    if (avr_regbit_get(avr, b->spi->spe) && avr_regbit_get(avr, b->spi->mstr)) {
        avr_raise_interrupt(avr, &b->spi->spi);
        mcp4922_byte(&b->dac, avr->data[b->spi->r_spdr]);
    }
    return 0;
}

static void spdr_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    board_t *b = param;
    avr_regbit_clear(avr, b->spi->spi.raised);
    avr_core_watch_write(avr, addr, v);
    avr_cycle_timer_register(avr, 8u * spi_divider(b), spi_done, b);
}

static void on_cs(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    mcp4922_cs((mcp4922_t *)param, value != 0);
}

static void on_ready(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    *(int *)param = value != 0;
}

static void on_ldac(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    mcp4922_ldac((mcp4922_t *)param, value != 0);
}

/* --- GPIOR0: marks a benchmark build writes (bench.c) ------------------------------ */

#define GPIOR0_ADDR 0x3Eu

static void mark_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    board_t *b = param;
    avr->data[addr] = v;
    fprintf(b->log, "%.4f mark %u %llu\n", t_us(avr), v, (unsigned long long)avr->cycle);
}

/* --- UART <-> pty ------------------------------------------------------------------ */

static void uart_fix_byte_time(board_t *b)
{
    /* simavr recomputes it whenever the firmware writes UBRR0. */
    if (b->uart->cycles_per_byte != b->byte_cycles) {
        b->byte_cycles = b->uart->cycles_per_byte * UART_BITS_PER_BYTE / 11u;
        b->uart->cycles_per_byte = b->byte_cycles;
    }
}

static avr_cycle_count_t uart_next_byte(avr_t *avr, avr_cycle_count_t when, void *param)
{
    board_t *b = param;
    uint8_t c;
    if (b->in_len == 0) {
        return 0;
    }
    /* The real UART holds two received bytes; a third completing while both are unread
     * is lost (DOR). simavr's 64-byte FIFO would keep it, so count it here. The bytes
     * in simavr's FIFO include the one completing now. */
    if (((b->uart->input.write + uart_fifo_fifo_size) - b->uart->input.read) % uart_fifo_fifo_size > 2) {
        b->overruns++;
        fprintf(b->log, "%.4f overrun\n", t_us(avr));
    }
    c = b->in[b->in_head];
    b->in_head = (b->in_head + 1u) % sizeof b->in;
    b->in_len--;
    if (b->trace) {
        fprintf(b->log, "%.4f rx %02X\n", t_us(avr), c);
    }
    avr_raise_irq(b->uart_in, c);
    return b->in_len ? when + b->byte_cycles : 0;
}

/* The transmitter as the chip has it: UDR0 and a shift register, so the next byte can be
 * written while one is on the wire (simavr 1.6 raises UDRE only once a byte is out). */
static void tx_start(board_t *b, uint8_t v);

static avr_cycle_count_t tx_shifted(avr_t *avr, avr_cycle_count_t when, void *param)
{
    board_t *b = param;
    (void)when;
    if (b->trace) {
        fprintf(b->log, "%.4f tx %02X\n", t_us(avr), b->tx_shift);
    }
    b->last_tx = avr->cycle;
    if (b->out_len < sizeof b->out) {
        b->out[b->out_len++] = b->tx_shift;
    } else {
        b->dropped_out++;
    }
    if (b->tx_held) {
        b->tx_held = 0;
        tx_start(b, b->tx_udr);
    } else {
        b->tx_busy = 0;
        avr_raise_interrupt(avr, &b->uart->txc);
    }
    return 0;
}

static void tx_start(board_t *b, uint8_t v)
{
    b->tx_busy = 1;
    b->tx_shift = v;
    avr_cycle_timer_register(b->avr, b->byte_cycles, tx_shifted, b);
    avr_raise_interrupt(b->avr, &b->uart->udrc); /* UDR0 is free again */
}

static void udr_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    board_t *b = param;
    (void)addr;
    if (!avr_regbit_get(avr, b->uart->txen)) {
        return;
    }
    avr_clear_interrupt(avr, &b->uart->udrc);
    avr_regbit_clear(avr, b->uart->udrc.raised);
    if (b->tx_busy) {
        b->tx_udr = v; /* the firmware waits for UDRE before writing again */
        b->tx_held = 1;
    } else {
        tx_start(b, v);
    }
}

static void pty_read(board_t *b)
{
    uint8_t buf[512];
    ssize_t n = read(b->pty, buf, sizeof buf);
    ssize_t i;
    int idle = b->in_len == 0;
    for (i = 0; i < n && b->in_len < sizeof b->in; i++) {
        b->in[(b->in_head + b->in_len) % sizeof b->in] = buf[i];
        b->in_len++;
    }
    if (idle && b->in_len) {
        /* The first byte's start bit begins now; the next follow back to back. */
        avr_cycle_timer_register(b->avr, 1, uart_next_byte, b);
    }
}

static void pty_flush(board_t *b)
{
    ssize_t n;
    if (b->out_len == 0 ||
        (b->avr->cycle - b->last_tx < FLUSH_IDLE_CYCLES && b->out_len < sizeof b->out / 2)) {
        return;
    }
    fflush(b->log); /* the log holds every byte before the host sees it */
    n = write(b->pty, b->out, b->out_len);
    if (n > 0) {
        memmove(b->out, b->out + n, b->out_len - (size_t)n);
        b->out_len -= (size_t)n;
    }
}

static int open_pty(board_t *b, char *name, size_t len)
{
    int master, slave;
    struct termios raw;
    if (openpty(&master, &slave, NULL, NULL, NULL) < 0) {
        return -1;
    }
    /* Raw before the host opens it, and the slave kept open so that a host closing its
     * end does not hang the master up. */
    tcgetattr(slave, &raw);
    cfmakeraw(&raw);
    tcsetattr(slave, TCSANOW, &raw);
    snprintf(name, len, "%s", ttyname(slave));
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    b->pty = master;
    return 0;
}

/* --- an AVR reset (its watchdog, a crash) ------------------------------------------- */

/* simavr drops every cycle timer on a reset: restart the board's own, forget a byte
 * half sent, and say so in the log. */
static void board_reset(avr_io_t *io)
{
    board_t *b = (board_t *)io;
    fprintf(b->log, "%.4f reset\n", t_us(b->avr));
    fflush(b->log);
    b->tx_busy = 0;
    b->tx_held = 0;
    if (b->in_len) {
        avr_cycle_timer_register(b->avr, 1, uart_next_byte, b);
    }
    avr_cycle_timer_register(b->avr, b->period_cycles, plant_period, b);
}

/* --- the wall clock ---------------------------------------------------------------- */

static long long now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void run(board_t *b)
{
    avr_t *avr = b->avr;
    long long start = now_ns();
    unsigned long slips = 0;
    while (!stopping) {
        int i;
        long long lead;
        struct pollfd pfd = {.fd = b->pty, .events = POLLIN};
        struct timespec wait = {0, 0};
        for (i = 0; i < STEPS_PER_CHECK; i++) {
            int state = avr_run(avr);
            if (state == cpu_Done || state == cpu_Crashed) {
                fprintf(stderr, "serial-bridge-sim: the AVR stopped (state %d) at %.4f us\n", state,
                        t_us(avr));
                return;
            }
        }
        uart_fix_byte_time(b);
        pty_flush(b);
        if (b->plant_pending) {
            plant_take(b, 0);
        }
        lead = (long long)((double)avr->cycle * 1e9 / F_CPU) - (now_ns() - start);
        if (lead < -SLIP_NS) {
            start += -lead; /* behind: carry on from here rather than race to catch up */
            slips++;
            lead = 0;
        }
        if (lead > LEAD_NS) {
            wait.tv_sec = lead / 1000000000LL;
            wait.tv_nsec = lead % 1000000000LL;
        }
        /* Sleep while ahead of the wall clock, but wake as soon as the host sends. */
        if (ppoll(&pfd, 1, &wait, NULL) > 0 && (pfd.revents & POLLIN)) {
            pty_read(b);
        }
    }
    fprintf(stderr,
            "serial-bridge-sim: stopped at %.6f s simulated; %lu overruns, %lu slips, %lu bytes "
            "for the host dropped, %lu malformed D/A words\n",
            t_us(avr) / 1e6, b->overruns, slips, b->dropped_out, b->dac.bad_words);
}

int main(int argc, char **argv)
{
    static board_t b;
    elf_firmware_t fw;
    char name[128];
    long period_us = 10000;
    int argi = 1;
    int ch;
    int ready = 0;
    struct sigaction sa;

    for (; argi < argc && strncmp(argv[argi], "--", 2) == 0; argi++) {
        if (strcmp(argv[argi], "--trace") == 0) {
            b.trace = 1;
        } else if (strcmp(argv[argi], "--period-us") == 0 && argi + 1 < argc) {
            period_us = strtol(argv[++argi], NULL, 10);
        } else {
            break;
        }
    }
    if (argc - argi != 2 || period_us <= 0) {
        fprintf(stderr, "usage: %s [--trace] [--period-us N] FIRMWARE.elf LOG\n", argv[0]);
        return 2;
    }
    plant_out = fdopen(dup(STDOUT_FILENO), "w");
    dup2(STDERR_FILENO, STDOUT_FILENO);
    if (!plant_out) {
        perror("serial-bridge-sim: stdout");
        return 2;
    }
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[argi], &fw) != 0) {
        fprintf(stderr, "serial-bridge-sim: cannot read %s\n", argv[argi]);
        return 2;
    }
    /* The ELF carries no .mmcu section: the board is an Uno's. */
    snprintf(fw.mmcu, sizeof fw.mmcu, "atmega328p");
    fw.frequency = F_CPU;
    b.log = fopen(argv[argi + 1], "w");
    if (!b.log) {
        perror(argv[argi + 1]);
        return 2;
    }
    b.avr = avr_make_mcu_by_name(fw.mmcu);
    if (!b.avr) {
        return 2;
    }
    avr_init(b.avr);
    avr_load_firmware(b.avr, &fw);
    b.avr->frequency = F_CPU;
    b.avr->vcc = b.avr->avcc = 5000;
    b.avr->aref = AREF_MV; /* else simavr assumes 3300 mV */
    b.avr->log = LOG_ERROR;

    b.uart = (avr_uart_t *)find_io(b.avr, "uart");
    b.spi = (avr_spi_t *)find_io(b.avr, "spi");
    {
        /* No 1 us sleep on every UCSR0A poll, no console echo. */
        uint32_t flags = 0;
        avr_ioctl(b.avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    }
    b.byte_cycles = b.uart->cycles_per_byte;
    b.uart_in = avr_io_getirq(b.avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    b.avr->io[AVR_DATA_TO_IO(b.uart->r_udr)].w.c = udr_write;
    b.avr->io[AVR_DATA_TO_IO(b.uart->r_udr)].w.param = &b;
    b.avr->io[AVR_DATA_TO_IO(b.spi->r_spdr)].w.c = spdr_write;
    b.avr->io[AVR_DATA_TO_IO(b.spi->r_spdr)].w.param = &b;

    b.io.kind = "prctl-board";
    b.io.reset = board_reset;
    avr_register_io(b.avr, &b.io);
    avr_register_io_write(b.avr, GPIOR0_ADDR, mark_write, &b);
    mcp4922_init(&b.dac, on_latch, &b);
    b.period_cycles = (avr_cycle_count_t)period_us * (F_CPU / 1000000u);
    avr_irq_register_notify(avr_io_getirq(b.avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 2), on_cs, &b.dac);
    avr_irq_register_notify(avr_io_getirq(b.avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 1), on_ldac, &b.dac);
    for (ch = 0; ch < 4; ch++) {
        b.adc[ch] = avr_io_getirq(b.avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + ch);
    }

    if (open_pty(&b, name, sizeof name) < 0) {
        perror("openpty");
        return 2;
    }
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    plant_step(&b); /* the inputs at power-on */
    avr_cycle_timer_register(b.avr, b.period_cycles, plant_period, &b);
    /* The pty's name once the firmware raises READY (D7, WIRING.md): a host cannot
     * send into the boot, whose UART is not listening yet. */
    avr_irq_register_notify(avr_io_getirq(b.avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 7), on_ready,
                            &ready);
    while (!ready && !stopping) {
        int state = avr_run(b.avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            break; /* a benchmark build ends without READY */
        }
    }
    fprintf(plant_out, "pty %s\n", name);
    fflush(plant_out);
    run(&b);
    fclose(b.log);
    return 0;
}
