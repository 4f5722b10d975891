#include "avoidance.h"

#include <stdint.h>

#define PI_F 3.14159265f
#define MAX_OUT 5

/* One triangle (l, p, r) of height h, as the constants its clipped area and moment need: clipped
   at t < h it loses the similar triangle above t, of scale k = 1 - t / h, area w k^2 and centroid
   p + k d with d = (l + r - 2 p) / 3. Folded here so that a step needs no division. */
typedef struct {
    float w, wc, wp, wd; /* area, area x centroid, area x apex, area x d */
    float inv_h;
} term_t;

#define TERM(l, p, r, h)                                                                        \
    {0.5f * ((r) - (l)) * (h), 0.5f * ((r) - (l)) * (h) * ((l) + (p) + (r)) / 3.0f,           \
     0.5f * ((r) - (l)) * (h) * (p), 0.5f * ((r) - (l)) * (h) * ((l) + (r) - 2.0f * (p)) / 3.0f, \
     1.0f / (h)}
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
static uint8_t fuzzify(float x, float *frac)
{
    const float inv_gap = 1.0f / 0.3f;
    if (x <= 0.2f) {
        *frac = 0.0f;
        return 0;
    }
    if (x >= 0.8f) {
        *frac = 1.0f;
        return 1;
    }
    if (x <= 0.5f) {
        *frac = (x - 0.2f) * inv_gap;
        return 0;
    }
    *frac = (x - 0.5f) * inv_gap;
    return 1;
}

/* Adds sign x area and moment of the term clipped at level t. */
static void add_clipped(const term_t *c, float t, int negative, float *area, float *moment)
{
    float a = c->w, m = c->wc;
    float k = 1.0f - t * c->inv_h;
    if (k > 0.0f) { /* minus the similar triangle above t */
        float k2 = k * k;
        a -= c->w * k2;
        m -= k2 * (c->wp + k * c->wd);
    }
    if (negative) {
        a = -a;
        m = -m;
    }
    *area += a;
    *moment += m;
}

static float evaluate(const system_t *s, float front, float side)
{
    float ff, fs, level[MAX_OUT];
    uint8_t i = fuzzify(front, &ff), j = fuzzify(side, &fs);
    const float mf[2] = {1.0f - ff, ff}, ms[2] = {1.0f - fs, fs};
    uint8_t fired = 0; /* bit o: output label o has a level > 0 */
    for (uint8_t a = 0; a < 2; a++)
        for (uint8_t b = 0; b < 2; b++) {
            float v = mf[a] < ms[b] ? mf[a] : ms[b];
            if (!(v > 0.0f))
                continue;
            uint8_t o = s->rule[i + a][j + b];
            if (!(fired & (1u << o))) {
                fired |= (uint8_t)(1u << o);
                level[o] = v;
            }
            else if (v > level[o])
                level[o] = v;
        }
    float area = 0.0f, moment = 0.0f;
    for (uint8_t k = 0; k < s->count; k++) {
        if (!(fired & (1u << k)))
            continue;
        add_clipped(&s->label[k], level[k], 0, &area, &moment);
        if (fired & (2u << k)) {
            float t = level[k] < level[k + 1] ? level[k] : level[k + 1];
            add_clipped(&s->pair[k], t, 1, &area, &moment);
        }
    }
    float out = area > 0.0f ? moment / area : 0.0f; /* 0: the plugins' default (never needed) */
    return out < s->lo ? s->lo : (out > s->hi ? s->hi : out);
}

float avoid_risk(float front, float nearer) { return evaluate(&risk, front, nearer); }
float avoid_turn(float front, float followed) { return evaluate(&turn, front, followed); }
float avoid_speed(float front, float followed) { return evaluate(&speed, front, followed); }
