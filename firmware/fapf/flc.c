#include "flc.h"

#include <math.h>
#include <string.h>

#include "q16.h"

#define GRID 101 /* points of the output universe [-1, 1] the tables integrate over */

/* Levels (1 - cos(pi j / 12)) / 2: denser near 0 (long sigmoid tails) and 1 (label peaks). */
static const float levels[FLC_LEVELS] = {
    0.0f, 0.0170370869f, 0.0669872981f, 0.146446609f, 0.25f, 0.370590477f, 0.5f,
    0.629409523f, 0.75f, 0.853553391f, 0.933012702f, 0.982962913f, 1.0f,
};
/* Set by flc_build: the levels in Q16; 2^32 / the gap to the next, so that a look-up needs no
   division; and per 1/64 of [0, 1] the last level at or below its start (the gaps are wider than
   1/64, so a level s lies at or above level band_level[s >> 10] and below the second next). */
#define BANDS 64
static q16_t level_q[FLC_LEVELS];
static uint32_t inverse_gap[FLC_LEVELS - 1];
static uint8_t band_level[BANDS];

static float clip01(float v) { return v < 0.0f ? 0.0f : (v > 1.0f ? 1.0f : v); }
static float minf(float a, float b) { return a < b ? a : b; }
static float sigmoid(float z) { return 1.0f / (1.0f + expf(-z)); }
static int16_t to_q15(float v) { return (int16_t)lroundf(v * FLC_Q15); }
static int16_t to_q14(float v) { return (int16_t)lroundf(v * 16384.0f); }

/* NB..PB centres {-c3, -c2, -c1, 0, c1, c2, c3} with c2 = r2 c3, c1 = r1 c2. */
static void centres(flc_shape_t s, float c[7])
{
    float c2 = s.r2 * s.c3, c1 = s.r1 * c2;
    const float half[4] = {0.0f, c1, c2, s.c3};
    for (int k = 0; k < 4; k++) {
        c[3 + k] = half[k];
        c[3 - k] = -half[k];
    }
}

/* Q15 centres and the inverse gaps of one input variable. */
static void input(flc_shape_t s, int16_t q[7], uint32_t inv_gap[6])
{
    float c[7];
    centres(s, c);
    for (int k = 0; k < 7; k++)
        q[k] = to_q15(c[k]);
    for (int k = 0; k < 6; k++)
        inv_gap[k] = UINT32_MAX / (uint32_t)(q[k + 1] - q[k]);
}

/* The first level at or above g: the bucket whose points lie below every higher level. */
static int bucket(float g)
{
    int lo = 0, hi = FLC_LEVELS - 1; /* levels[lo] < g <= levels[hi], or g == 0 */
    if (g <= 0.0f)
        return 0;
    while (hi - lo > 1) {
        int m = (lo + hi) / 2;
        if (g > levels[m])
            lo = m;
        else
            hi = m;
    }
    return hi;
}

/* Sum over the grid of w min(t, g) at every level t, from per-bucket sums: points in buckets
   <= j contribute w g (acc), the others w t (their weights, summed from above); in Q14. */
static void finish(const float acc[FLC_LEVELS], const float weight[FLC_LEVELS], int16_t out[FLC_LEVELS])
{
    float above[FLC_LEVELS], sum = 0.0f, below = 0.0f;
    for (int j = FLC_LEVELS - 1; j >= 0; j--) {
        above[j] = sum; /* weight of the buckets above j */
        sum += weight[j];
    }
    for (int j = 0; j < FLC_LEVELS; j++) {
        below += acc[j];
        out[j] = to_q14(levels[j] * above[j] + below);
    }
}

void flc_build(flc_t *f, flc_shape_t e, flc_shape_t de, flc_shape_t u, float steepness)
{
    float c[7], mid[6], slope[6];
    /* per term and bucket: trapezoid weights of area and moment, and those times the term */
    float weight_a[FLC_TERMS][FLC_LEVELS], weight_m[FLC_TERMS][FLC_LEVELS];
    float area[FLC_TERMS][FLC_LEVELS], moment[FLC_TERMS][FLC_LEVELS];
    for (int j = 0; j < FLC_LEVELS; j++)
        level_q[j] = (q16_t)lroundf(levels[j] * (float)Q16_ONE);
    for (int j = 0; j < FLC_LEVELS - 1; j++)
        inverse_gap[j] = UINT32_MAX / (uint32_t)(level_q[j + 1] - level_q[j]);
    for (int b = 0, j = 0; b < BANDS; b++) {
        while (j + 1 < FLC_LEVELS - 1 && level_q[j + 1] <= (uint16_t)(b << 10))
            j++;
        band_level[b] = (uint8_t)j;
    }
    input(e, f->e, f->inv_e);
    input(de, f->de, f->inv_de);
    centres(u, c);
    for (int k = 0; k < 6; k++) { /* each label crosses 0.5 midway to its neighbours */
        mid[k] = 0.5f * (c[k] + c[k + 1]);
        slope[k] = 2.0f * steepness / (c[k + 1] - c[k]);
    }
    memset(weight_a, 0, sizeof weight_a);
    memset(weight_m, 0, sizeof weight_m);
    memset(area, 0, sizeof area);
    memset(moment, 0, sizeof moment);
    const float h = 2.0f / (GRID - 1);
    for (int i = 0; i < GRID; i++) {
        float x = -1.0f + h * (float)i;
        /* trapezoid-rule weights of area and moment (fapf_core/fuzzy/defuzz.py) */
        float wa = (i == 0 || i == GRID - 1) ? 0.5f * h : h;
        float wm = i == 0 ? h * (2.0f * x + (x + h)) / 6.0f
                 : i == GRID - 1 ? h * ((x - h) + 2.0f * x) / 6.0f : h * x;
        float s[4];
        for (int k = 0; k < 4; k++)
            s[k] = sigmoid(slope[2 + k] * (x - mid[2 + k]));
        float g[FLC_TERMS];
        g[0] = clip01(s[0] - s[1]); /* Z */
        g[1] = clip01(s[1] - s[2]); /* PS */
        g[2] = clip01(s[2] - s[3]); /* PM */
        g[3] = s[3];                /* PB */
        for (int k = 0; k < 3; k++)
            g[4 + k] = minf(g[k], g[k + 1]);
        for (int t = 0; t < FLC_TERMS; t++) {
            int b = bucket(g[t]);
            weight_a[t][b] += wa;
            weight_m[t][b] += wm;
            area[t][b] += wa * g[t];
            moment[t][b] += wm * g[t];
        }
    }
    for (int t = 0; t < FLC_TERMS; t++) {
        finish(area[t], weight_a[t], f->area[t]);
        finish(moment[t], weight_m[t], f->moment[t]);
    }
}

/* Label i and i + 1 hold x, with memberships 1 - *frac and *frac (shoulders beyond +-c3). */
static uint8_t fuzzify(const int16_t c[7], const uint32_t inv_gap[6], int16_t x, q16_t *frac)
{
    if (x <= c[0]) {
        *frac = 0;
        return 0;
    }
    if (x >= c[6]) {
        *frac = Q16_ONE;
        return 5;
    }
    uint8_t i = 0;
    while (x >= c[i + 1])
        i++;
    *frac = (q16_t)(((uint32_t)(uint16_t)(x - c[i]) * inv_gap[i]) >> 16);
    return i;
}

typedef struct {
    int16_t area, moment;
} term_t;

/* Area and moment of table term t at level s. */
static term_t term(const flc_t *f, uint8_t t, q16_t s)
{
    uint8_t j = band_level[s >> 10]; /* level_q[j] <= s < level_q[j + 2] */
    if (j < FLC_LEVELS - 2 && s >= level_q[j + 1])
        j++;
    q16_t r = (q16_t)(((uint32_t)(uint16_t)(s - level_q[j]) * inverse_gap[j]) >> 16);
    const int16_t *a = &f->area[t][j], *m = &f->moment[t][j];
    term_t out = {(int16_t)(a[0] + q14_scale((int16_t)(a[1] - a[0]), r)),
                  (int16_t)(m[0] + q14_scale((int16_t)(m[1] - m[0]), r))};
    return out;
}

float flc_eval(const flc_t *f, int16_t e, int16_t de)
{
    q16_t fe, fd, s[7] = {0}; /* s[k]: level of output label k, 0 when no rule fires it */
    uint8_t ie = fuzzify(f->e, f->inv_e, e, &fe), id = fuzzify(f->de, f->inv_de, de, &fd);
    const q16_t mu_e[2] = {(q16_t)(Q16_ONE - fe), fe}, mu_d[2] = {(q16_t)(Q16_ONE - fd), fd};
    for (uint8_t a = 0; a < 2; a++)
        for (uint8_t b = 0; b < 2; b++) { /* the four rules that can fire */
            q16_t level = q16_min(mu_e[a], mu_d[b]);
            int8_t o = (int8_t)(ie + a + id + b - 3);
            o = o < 0 ? 0 : (o > 6 ? 6 : o);
            if (level > s[o])
                s[o] = level;
        }
    /* label k is the mirror image of label 6 - k, the pair (k, k + 1) that of (5 - k, 6 - k):
       their moments change sign; pairs are subtracted */
    int32_t area = 0, moment = 0;
    for (uint8_t k = 0; k < 7; k++) {
        if (!s[k])
            continue;
        term_t x = term(f, k >= 3 ? k - 3 : 3 - k, s[k]), y = {0, 0};
        if (k < 6 && s[k + 1])
            y = term(f, k >= 3 ? k + 1 : 6 - k, q16_min(s[k], s[k + 1]));
        area += x.area - y.area;
        moment += k >= 3 ? x.moment - y.moment : y.moment - x.moment;
    }
    return (float)moment / (float)area;
}
