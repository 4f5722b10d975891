/* Little-endian field access for message payloads, independent of the host's byte order and alignment. */
#ifndef FAPF_LE_H
#define FAPF_LE_H

#include <stdint.h>
#include <string.h>

static inline void le_put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static inline void le_put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v; /* shifts by whole bytes: the AVR needs no shift loop */
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static inline uint16_t le_get16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static inline uint32_t le_get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* IEEE-754 binary32 (float is binary32 on the AVR and on the host). */
static inline void le_putf(uint8_t *p, float v)
{
    uint32_t u;
    memcpy(&u, &v, 4);
    le_put32(p, u);
}

static inline float le_getf(const uint8_t *p)
{
    uint32_t u = le_get32(p);
    float v;
    memcpy(&v, &u, 4);
    return v;
}

#endif
