/* One fuzzy PD controller of the paper (fapf_core/fuzzy/pd.py): normalised e, de in [-1, 1] -> u.

   Seven labels NB..PB per variable with centres {-c3, -c2, -c1, 0, c1, c2, c3}; triangular inputs,
   sigmoid / difference-of-sigmoid outputs of the given steepness, the 49 Mac Vicar-Whelan rules
   (output label = clip(i_e + i_de - 3)), min AND, max aggregation, centroid on the 201-point grid.

   Approximation (the exact grid centroid is too slow for the AVR): two labels per input fire, so
   four rules and at most three consecutive output labels a, b, c. The aggregated set
   max(A, B, C) of the clipped MFs is summed by inclusion-exclusion as A + B + C - min(A, B) -
   min(B, C); the two dropped terms, min(A, C) - min(A, B, C), cancel but for sigmoid tails. Each
   term, e.g. the area of min(t, min(m_a, m_b)), is a function of one level t only, tabulated at
   FLC_LEVELS levels (denser near 0 and 1, where it bends most) on a 101-point grid and
   interpolated. The output labels are symmetric, so only Z..PB and their neighbour pairs are kept.
   A step works in fixed point (q16.h): inputs Q15, memberships and levels Q16, tables Q14, and
   one division for the centroid. Measured against the Python FLC: within 0.5 % of the output
   range (tests/firmware/test_golden.py). */
#ifndef FAPF_FLC_H
#define FAPF_FLC_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FLC_LEVELS 13
#define FLC_TERMS 7 /* single labels Z, PS, PM, PB, then the pairs (Z, PS), (PS, PM), (PM, PB) */
#define FLC_Q15 32767.0f /* an input of 1 */

typedef struct {
    int16_t e[7], de[7];                   /* input label centres NB..PB, Q15 */
    uint32_t inv_e[6], inv_de[6];          /* 2^32 / gap between neighbouring centres */
    int16_t area[FLC_TERMS][FLC_LEVELS];   /* integral of min(level, term) over the universe, Q14 */
    int16_t moment[FLC_TERMS][FLC_LEVELS]; /* and its first moment */
} flc_t;

/* Label centres of each variable from its c3 and ratios r2 = c2/c3, r1 = c1/c2 (as the plugin). */
typedef struct {
    float c3, r2, r1;
} flc_shape_t;

/* Builds the tables: about 2.6 M cycles (0.17 s) on the AVR for 404 sigmoids and 707 bucket sums.
   The output universe is [-1, 1]. */
void flc_build(flc_t *f, flc_shape_t e, flc_shape_t de, flc_shape_t u, float steepness);

/* Crisp output in [-1, 1] for e, de in Q15 (-1 .. 1 as -32767 .. 32767; beyond +-c3 the shoulder
   labels hold). */
float flc_eval(const flc_t *f, int16_t e, int16_t de);

#ifdef __cplusplus
}
#endif

#endif
