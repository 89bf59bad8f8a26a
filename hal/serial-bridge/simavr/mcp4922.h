/*
 * The MCP4922 dual 12-bit DAC as the bridge drives it (WIRING.md): 16-bit words clocked
 * in while /CS is low, held in each channel's input register, moved to both outputs at
 * once by /LDAC going low (or at /CS rising while /LDAC is held low).
 */
#ifndef PRCTL_MCP4922_H
#define PRCTL_MCP4922_H

#include <stdint.h>

typedef struct mcp4922 mcp4922_t;
typedef void (*mcp4922_latched_t)(mcp4922_t *dac, void *param);

struct mcp4922 {
    uint16_t out[2];   /* the codes on VOUTA, VOUTB */
    uint16_t input[2]; /* written, not latched yet */
    uint16_t shift;
    uint8_t bits;
    uint8_t cs_high, ldac_high;
    unsigned long bad_words; /* not 16 bits between /CS edges, or not the bridge's mode */
    mcp4922_latched_t latched;
    void *param;
};

void mcp4922_init(mcp4922_t *dac, mcp4922_latched_t latched, void *param);
void mcp4922_byte(mcp4922_t *dac, uint8_t byte); /* one SPI byte, MSB first */
void mcp4922_cs(mcp4922_t *dac, int high);
void mcp4922_ldac(mcp4922_t *dac, int high);

#endif
