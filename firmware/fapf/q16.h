/* Fixed point for the fuzzy layers, where the AVR has no floating point in hardware and a float
   multiply costs about 140 cycles: memberships and levels in [0, 1] as unsigned Q16 (Q16_ONE =
   0xFFFF stands for 1, off by 1.5e-5), areas and moments as signed Q14 (|v| < 2). Products are
   16 x 16 -> 32-bit multiplies (about 20 cycles) whose high word is the result, so that no shift
   loop is needed. */
#ifndef FAPF_Q16_H
#define FAPF_Q16_H

#include <stdint.h>

typedef uint16_t q16_t;

#define Q16_ONE 0xFFFFu
#define Q16(x) ((q16_t)((x) * 65535.0f + 0.5f))                          /* a constant in [0, 1] */
#define Q14(x) ((int16_t)((x) * 16384.0f + ((x) < 0.0f ? -0.5f : 0.5f))) /* a constant in (-2, 2) */

static inline q16_t q16_mul(q16_t a, q16_t b) { return (q16_t)(((uint32_t)a * b) >> 16); }

/* A Q14 value times a Q16 fraction. */
static inline int16_t q14_scale(int16_t v, q16_t f) { return (int16_t)(((int32_t)v * f) >> 16); }

static inline q16_t q16_min(q16_t a, q16_t b) { return a < b ? a : b; }

#endif
