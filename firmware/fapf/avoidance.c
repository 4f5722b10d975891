#include "avoidance.h"

#define PI_F 3.14159265f
#define MAX_OUT 5

/* A system: its output label centres (ascending) and the rule table, rows front, columns side,
   cells the output label index (the tables of avoidance.py). */
typedef struct {
    float centre[MAX_OUT];
    int count;
    unsigned char rule[3][3];
    float lo, hi; /* the result is clipped to this range */
} system_t;

static const system_t risk = { /* Low, Medium, High */
    {0.0f, 0.5f, 1.0f}, 3, {{2, 2, 2}, {2, 1, 1}, {1, 0, 0}}, 0.0f, 1.0f};
static const system_t turn = { /* Toward, Zero, Small, Medium, Big */
    {-PI_F / 8, 0.0f, PI_F / 8, PI_F / 4, PI_F / 2}, 5, {{4, 4, 4}, {3, 3, 2}, {2, 1, 0}},
    -PI_F / 8, PI_F / 2};
static const system_t speed = { /* Slow, Medium, Fast */
    {0.1f, 0.5f, 1.0f}, 3, {{0, 0, 0}, {0, 1, 1}, {1, 2, 1}}, 0.0f, 1.0f};

/* Near, Medium, Far memberships of a normalised distance. */
static void fuzzify(float x, float mu[3])
{
    x = x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x);
    mu[0] = x <= 0.2f ? 1.0f : (x >= 0.5f ? 0.0f : (0.5f - x) / 0.3f);
    mu[2] = x <= 0.5f ? 0.0f : (x >= 0.8f ? 1.0f : (x - 0.5f) / 0.3f);
    mu[1] = x <= 0.2f || x >= 0.8f ? 0.0f : (x <= 0.5f ? (x - 0.2f) / 0.3f : (0.8f - x) / 0.3f);
}

/* Adds sign x area and moment of the triangle (l, p, r) of height top clipped at level t. */
static void add_clipped(float l, float p, float r, float top, float t, float sign, float *area,
                        float *moment)
{
    float whole = 0.5f * (r - l) * top;
    float a = whole, m = whole * (l + p + r) / 3.0f;
    if (t < top) { /* minus the similar triangle above t */
        float k = 1.0f - t / top;
        float cut = whole * k * k;
        float l2 = p - k * (p - l), r2 = p + k * (r - p);
        a -= cut;
        m -= cut * (l2 + p + r2) / 3.0f;
    }
    *area += sign * a;
    *moment += sign * m;
}

static float evaluate(const system_t *s, float front, float side)
{
    float mf[3], ms[3], level[MAX_OUT] = {0};
    fuzzify(front, mf);
    fuzzify(side, ms);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            float a = mf[i] < ms[j] ? mf[i] : ms[j];
            int o = s->rule[i][j];
            if (a > level[o])
                level[o] = a;
        }
    /* triangle k spans its neighbours' centres; the outer ones one gap beyond (avoidance._labels) */
    const float *c = s->centre;
    int n = s->count;
    float area = 0.0f, moment = 0.0f;
    for (int k = 0; k < n; k++) {
        float l = k > 0 ? c[k - 1] : 2.0f * c[0] - c[1];
        float r = k < n - 1 ? c[k + 1] : 2.0f * c[n - 1] - c[n - 2];
        if (level[k] > 0.0f)
            add_clipped(l, c[k], r, 1.0f, level[k], 1.0f, &area, &moment);
        if (k < n - 1 && level[k] > 0.0f && level[k + 1] > 0.0f) {
            float t = level[k] < level[k + 1] ? level[k] : level[k + 1];
            add_clipped(c[k], 0.5f * (c[k] + c[k + 1]), c[k + 1], 0.5f, t, -1.0f, &area, &moment);
        }
    }
    float out = area > 0.0f ? moment / area : 0.0f; /* 0: the plugins' default (never needed) */
    return out < s->lo ? s->lo : (out > s->hi ? s->hi : out);
}

float avoid_risk(float front, float nearer) { return evaluate(&risk, front, nearer); }
float avoid_turn(float front, float followed) { return evaluate(&turn, front, followed); }
float avoid_speed(float front, float followed) { return evaluate(&speed, front, followed); }
