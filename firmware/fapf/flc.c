#include "flc.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#define GRID 101 /* points of the output universe [-1, 1] the tables integrate over */

/* Levels (1 - cos(pi j / 12)) / 2: denser near 0 (long sigmoid tails) and 1 (label peaks). */
static const float levels[FLC_LEVELS] = {
    0.0f, 0.0170370869f, 0.0669872981f, 0.146446609f, 0.25f, 0.370590477f, 0.5f,
    0.629409523f, 0.75f, 0.853553391f, 0.933012702f, 0.982962913f, 1.0f,
};
/* 1 / (levels[j + 1] - levels[j]), so that a look-up needs no division. */
static const float inverse_gap[FLC_LEVELS - 1] = {
    58.6954805f, 20.0199354f, 12.5850575f, 9.65685425f, 8.29252874f, 7.72740661f,
    7.72740661f, 8.29252874f, 9.65685425f, 12.5850575f, 20.0199354f, 58.6954805f,
};

static float clip01(float v) { return v < 0.0f ? 0.0f : (v > 1.0f ? 1.0f : v); }
static float minf(float a, float b) { return a < b ? a : b; }
static float sigmoid(float z) { return 1.0f / (1.0f + expf(-z)); }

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

/* The bits of a float: for non-negative floats their order is that of the values, and an
   integer comparison costs a few cycles where a float one is a library call. */
static uint32_t bits(float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

/* Bits of levels[], for the look-up's search. */
static uint32_t level_bits[FLC_LEVELS];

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
   <= j contribute w g (acc), the others w t (their weights, summed from above). */
static void finish(float acc[FLC_LEVELS], float weight[FLC_LEVELS])
{
    float above = 0.0f, below = 0.0f;
    for (int j = FLC_LEVELS - 1; j >= 0; j--) {
        float w = weight[j];
        weight[j] = above; /* weight of the buckets above j */
        above += w;
    }
    for (int j = 0; j < FLC_LEVELS; j++) {
        below += acc[j];
        acc[j] = levels[j] * weight[j] + below;
    }
}

void flc_build(flc_t *f, flc_shape_t e, flc_shape_t de, flc_shape_t u, float steepness)
{
    float c[7], mid[6], slope[6];
    float weight_a[FLC_TERMS][FLC_LEVELS], weight_m[FLC_TERMS][FLC_LEVELS];
    for (int j = 0; j < FLC_LEVELS; j++)
        level_bits[j] = bits(levels[j]);
    centres(e, f->e);
    centres(de, f->de);
    centres(u, c);
    for (int k = 0; k < 6; k++) {
        f->inv_e[k] = 1.0f / (f->e[k + 1] - f->e[k]);
        f->inv_de[k] = 1.0f / (f->de[k + 1] - f->de[k]);
    }
    for (int k = 0; k < 6; k++) { /* each label crosses 0.5 midway to its neighbours */
        mid[k] = 0.5f * (c[k] + c[k + 1]);
        slope[k] = 2.0f * steepness / (c[k + 1] - c[k]);
    }
    memset(f->area, 0, sizeof f->area);
    memset(f->moment, 0, sizeof f->moment);
    memset(weight_a, 0, sizeof weight_a);
    memset(weight_m, 0, sizeof weight_m);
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
            f->area[t][b] += wa * g[t];
            f->moment[t][b] += wm * g[t];
        }
    }
    for (int t = 0; t < FLC_TERMS; t++) {
        finish(f->area[t], weight_a[t]);
        finish(f->moment[t], weight_m[t]);
    }
}

/* Label i and i + 1 hold x, with memberships 1 - *frac and *frac (shoulders beyond +-c3). */
static uint8_t fuzzify(const float c[7], const float inv_gap[6], float x, float *frac)
{
    if (x <= c[0]) {
        *frac = 0.0f;
        return 0;
    }
    if (x >= c[6]) {
        *frac = 1.0f;
        return 5;
    }
    uint8_t i = 0;
    while (x >= c[i + 1])
        i++;
    *frac = (x - c[i]) * inv_gap[i];
    return i;
}

/* Adds (area, moment) of table term t at level s in [0, 1], negated (subtract) and/or with the
   moment negated (mirror: the negative labels). */
static void add_term(const flc_t *f, uint8_t t, uint8_t mirror, uint8_t subtract, float s,
                     float *area, float *moment)
{
    uint32_t key = bits(s);
    uint8_t lo = 0, hi = FLC_LEVELS - 1;
    while (hi - lo > 1) { /* levels[lo] <= s <= levels[hi] */
        uint8_t m = (uint8_t)((lo + hi) / 2);
        if (key < level_bits[m])
            hi = m;
        else
            lo = m;
    }
    float r = (s - levels[lo]) * inverse_gap[lo];
    const float *a = f->area[t], *m = f->moment[t];
    float da = a[lo] + r * (a[hi] - a[lo]), dm = m[lo] + r * (m[hi] - m[lo]);
    if (mirror != subtract) /* the moment's sign */
        dm = -dm;
    if (subtract)
        da = -da;
    *area += da;
    *moment += dm;
}

float flc_eval(const flc_t *f, float e, float de)
{
    float fe, fd, s[7];
    uint8_t ie = fuzzify(f->e, f->inv_e, e, &fe), id = fuzzify(f->de, f->inv_de, de, &fd);
    const float mu_e[2] = {1.0f - fe, fe}, mu_d[2] = {1.0f - fd, fd};
    uint8_t fired = 0; /* bit k: s[k] > 0 */
    for (uint8_t a = 0; a < 2; a++)
        for (uint8_t b = 0; b < 2; b++) { /* the four rules that can fire */
            float level = minf(mu_e[a], mu_d[b]);
            if (!(level > 0.0f))
                continue;
            int8_t o = (int8_t)(ie + a + id + b - 3);
            o = o < 0 ? 0 : (o > 6 ? 6 : o);
            if (!(fired & (1u << o))) {
                fired |= (uint8_t)(1u << o);
                s[o] = level;
            }
            else if (bits(level) > bits(s[o]))
                s[o] = level;
        }
    float area = 0.0f, moment = 0.0f;
    for (uint8_t k = 0; k < 7; k++) {
        if (!(fired & (1u << k)))
            continue;
        /* label k is the mirror image of label 6 - k */
        add_term(f, k >= 3 ? k - 3 : 3 - k, k < 3, 0, s[k], &area, &moment);
        if (fired & (2u << k)) /* pair (k, k + 1) mirrors (5 - k, 6 - k) */
            add_term(f, k >= 3 ? k + 1 : 6 - k, k < 3, 1,
                     bits(s[k]) < bits(s[k + 1]) ? s[k] : s[k + 1], &area, &moment);
    }
    return moment / area;
}
