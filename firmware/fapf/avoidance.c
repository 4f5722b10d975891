#include "avoidance.h"

#define PI_F 3.14159265f
#define MAX_OUT 5

/* One triangle (l, p, r) of height h, as the Q14 constants its clipped area and moment need:
   clipped at t < h it loses the similar triangle above t, of scale k = 1 - t / h, area w k^2 and
   centroid p + k d with d = (l + r - 2 p) / 3. */
typedef struct {
    int16_t w, wc, wp, wd; /* area, area x centroid, area x apex, area x d */
} term_t;

#define TERM(l, p, r, h)                                                                         \
    {Q14(0.5f * ((r) - (l)) * (h)), Q14(0.5f * ((r) - (l)) * (h) * ((l) + (p) + (r)) / 3.0f),     \
     Q14(0.5f * ((r) - (l)) * (h) * (p)),                                                         \
     Q14(0.5f * ((r) - (l)) * (h) * ((l) + (r) - 2.0f * (p)) / 3.0f)}
/* Label k spans its neighbours' centres, the outer ones one gap beyond (avoidance._labels); the
   pair (k, k + 1) overlaps in the half-height triangle between their centres. */
#define LABEL(l, p, r) TERM(l, p, r, 1.0f)
#define PAIR(a, b) TERM(a, 0.5f * ((a) + (b)), b, 0.5f)

/* A system: its output labels and neighbour pairs, and the rule table, rows front, columns side,
   cells the output label index (the tables of avoidance.py). */
typedef struct {
    term_t label[MAX_OUT], pair[MAX_OUT - 1];
    uint8_t count;
    uint8_t rule[3][3];
    float lo, hi; /* the result is clipped to this range */
} system_t;

/* Low, Medium, High at 0, 0.5, 1 */
static const system_t risk = {
    {LABEL(-0.5f, 0.0f, 0.5f), LABEL(0.0f, 0.5f, 1.0f), LABEL(0.5f, 1.0f, 1.5f)},
    {PAIR(0.0f, 0.5f), PAIR(0.5f, 1.0f)},
    3, {{2, 2, 2}, {2, 1, 1}, {1, 0, 0}}, 0.0f, 1.0f};
/* Toward, Zero, Small, Medium, Big at -pi/8, 0, pi/8, pi/4, pi/2 */
static const system_t turn = {
    {LABEL(-PI_F / 4, -PI_F / 8, 0.0f), LABEL(-PI_F / 8, 0.0f, PI_F / 8),
     LABEL(0.0f, PI_F / 8, PI_F / 4), LABEL(PI_F / 8, PI_F / 4, PI_F / 2),
     LABEL(PI_F / 4, PI_F / 2, 3 * PI_F / 4)},
    {PAIR(-PI_F / 8, 0.0f), PAIR(0.0f, PI_F / 8), PAIR(PI_F / 8, PI_F / 4), PAIR(PI_F / 4, PI_F / 2)},
    5, {{4, 4, 4}, {3, 3, 2}, {2, 1, 0}}, -PI_F / 8, PI_F / 2};
/* Slow, Medium, Fast at 0.1, 0.5, 1 */
static const system_t speed = {
    {LABEL(-0.3f, 0.1f, 0.5f), LABEL(0.1f, 0.5f, 1.0f), LABEL(0.5f, 1.0f, 1.5f)},
    {PAIR(0.1f, 0.5f), PAIR(0.5f, 1.0f)},
    3, {{0, 0, 0}, {0, 1, 1}, {1, 2, 1}}, 0.0f, 1.0f};

/* Near, Medium, Far (trapezoid, triangle, trapezoid at 0.2, 0.5, 0.8) of a normalised distance:
   at most labels i and i + 1 hold it, with memberships 1 - *frac and *frac. */
static uint8_t fuzzify(q16_t x, q16_t *frac)
{
    const q16_t near = Q16(0.2f), medium = Q16(0.5f), far = Q16(0.8f);
    if (x <= near) {
        *frac = 0;
        return 0;
    }
    if (x >= far) {
        *frac = Q16_ONE;
        return 1;
    }
    uint8_t i = x > medium;
    uint16_t d = (uint16_t)(x - (i ? medium : near));
    uint32_t f = 3u * (uint32_t)d + q16_mul(d, Q16(1.0f / 3.0f)); /* d / 0.3 = 3 d + d / 3 */
    *frac = f < Q16_ONE ? (q16_t)f : Q16_ONE;
    return i;
}

/* Adds (area, moment) of the term clipped at level t, subtracted for a pair (of height 1/2). */
static void add_clipped(const term_t *c, q16_t t, uint8_t pair, int32_t *area, int32_t *moment)
{
    q16_t k = pair ? (t < Q16(0.5f) ? (q16_t)(Q16_ONE - 2u * t) : 0) : (q16_t)(Q16_ONE - t);
    q16_t k2 = q16_mul(k, k);
    int16_t a = (int16_t)(c->w - q14_scale(c->w, k2));
    int16_t m = (int16_t)(c->wc - q14_scale((int16_t)(c->wp + q14_scale(c->wd, k)), k2));
    if (pair) {
        a = (int16_t)-a;
        m = (int16_t)-m;
    }
    *area += a;
    *moment += m;
}

static float evaluate(const system_t *s, q16_t front, q16_t side)
{
    q16_t ff, fs, level[MAX_OUT] = {0}; /* level[o]: of output label o, 0 when no rule fires it */
    uint8_t i = fuzzify(front, &ff), j = fuzzify(side, &fs);
    const q16_t mf[2] = {(q16_t)(Q16_ONE - ff), ff}, ms[2] = {(q16_t)(Q16_ONE - fs), fs};
    for (uint8_t a = 0; a < 2; a++)
        for (uint8_t b = 0; b < 2; b++) {
            q16_t v = q16_min(mf[a], ms[b]);
            uint8_t o = s->rule[i + a][j + b];
            if (v > level[o])
                level[o] = v;
        }
    int32_t area = 0, moment = 0;
    for (uint8_t k = 0; k < s->count; k++) {
        if (!level[k])
            continue;
        add_clipped(&s->label[k], level[k], 0, &area, &moment);
        if (k + 1 < s->count && level[k + 1])
            add_clipped(&s->pair[k], q16_min(level[k], level[k + 1]), 1, &area, &moment);
    }
    /* a rule fires at 1/2 or more, so area > 0; 0 would be the plugins' default */
    float out = area > 0 ? (float)moment / (float)area : 0.0f;
    return out < s->lo ? s->lo : (out > s->hi ? s->hi : out);
}

float avoid_risk(q16_t front, q16_t nearer) { return evaluate(&risk, front, nearer); }
float avoid_turn(q16_t front, q16_t followed) { return evaluate(&turn, front, followed); }
float avoid_speed(q16_t front, q16_t followed) { return evaluate(&speed, front, followed); }
