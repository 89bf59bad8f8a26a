/* The MCP4922's digital side; see mcp4922.h. */
#include "mcp4922.h"

#include <string.h>

/* Command nibble: bit 15 the channel (B), 14 buffered VREF, 13 gain 1x, 12 active. */
#define MCP4922_CHANNEL_B 0x8000u
#define MCP4922_GAIN_1X 0x2000u
#define MCP4922_ACTIVE 0x1000u

void mcp4922_init(mcp4922_t *dac, mcp4922_latched_t latched, void *param)
{
    memset(dac, 0, sizeof *dac);
    /* At its power-on the DAC is 0 V out, code 0; the pull-ups hold /CS and /LDAC. */
    dac->cs_high = 1;
    dac->ldac_high = 1;
    dac->latched = latched;
    dac->param = param;
}

static void latch(mcp4922_t *dac)
{
    dac->out[0] = dac->input[0];
    dac->out[1] = dac->input[1];
    dac->latched(dac, dac->param);
}

void mcp4922_byte(mcp4922_t *dac, uint8_t byte)
{
    if (dac->cs_high) {
        return; /* not addressed */
    }
    dac->shift = (uint16_t)((dac->shift << 8) | byte);
    dac->bits = (uint8_t)(dac->bits + 8u);
}

void mcp4922_cs(mcp4922_t *dac, int high)
{
    if (high && !dac->cs_high) {
        uint16_t w = dac->shift;
        /* A shutdown or 2x-gain word would be a firmware bug: count it, apply nothing. */
        if (dac->bits != 16 || !(w & MCP4922_GAIN_1X) || !(w & MCP4922_ACTIVE)) {
            dac->bad_words++;
        } else {
            dac->input[(w & MCP4922_CHANNEL_B) ? 1 : 0] = (uint16_t)(w & 0x0FFFu);
            if (!dac->ldac_high) {
                latch(dac);
            }
        }
    }
    if (!high) {
        dac->shift = 0;
        dac->bits = 0;
    }
    dac->cs_high = (uint8_t)(high != 0);
}

void mcp4922_ldac(mcp4922_t *dac, int high)
{
    if (!high && dac->ldac_high) {
        latch(dac);
    }
    dac->ldac_high = (uint8_t)(high != 0);
}
