#include "fapf.h"

#include <math.h>

#include "avoidance.h"
#include "odometry.h"

#define PI_F 3.14159265f
#define TIE_MM 50         /* readings closer than this count as equal when choosing a side */
#define TAN_TIE 0.0500417f /* tan(0.05): headings closer than 0.05 rad count as equal */

void fapf_configure(fapf_t *s, const float p[PARAM_COUNT], float dt)
{
    float range = p[PARAM_AVOID_RANGE];
    apf_configure(&s->apf, p);
    s->range_scale = (uint32_t)(4096.0f * (float)Q16_ONE / (1000.0f * range) + 0.5f);
    s->range_mm = (uint16_t)ceilf(1000.0f * range); /* mm < range_mm exactly when mm / 1000 < range */
    s->turn_step = p[PARAM_TURN_RATE] * dt;
}

void fapf_reset(fapf_t *s)
{
    s->side = 0;
    s->start_distance = INFINITY;
    s->hold = 0.0f;
}

/* A distance over avoid_range, at most 1; a reading at the sensor's range (nothing seen) is 1
   too, even when the sensor reaches less far than avoid_range. */
static q16_t normalised(const fapf_t *s, uint16_t mm)
{
    if (mm >= IR_MAX_MM)
        return Q16_ONE;
    uint32_t q = ((uint32_t)mm * s->range_scale) >> 12;
    return q < Q16_ONE ? (q16_t)q : Q16_ONE;
}

static uint16_t min_mm(uint16_t a, uint16_t b) { return a < b ? a : b; }

/* The more open side, 0 on a tie. */
static int8_t open_side(uint16_t left, uint16_t right)
{
    return left > right + TIE_MM ? 1 : (right > left + TIE_MM ? -1 : 0);
}

/* On a tie the side the APF points to; on a tie again, left. */
static int8_t apf_side(const apf_force_t *f)
{
    if (f->x > 0.0f && fabsf(f->y) <= TAN_TIE * f->x)
        return 1; /* the APF points ahead */
    return f->y < 0.0f ? -1 : 1;
}

/* |F| < stuck_ratio |F_att|, or F pointing away from the goal, near a sensed obstacle. */
static int stuck(const float p[PARAM_COUNT], const apf_force_t *f)
{
    float limit = p[PARAM_STUCK_RATIO] * f->attraction;
    int weak = f->x * f->x + f->y * f->y < limit * limit;
    int pushed_back = f->x * f->goal_x + f->y * f->goal_y < 0.0f; /* cos(theta_F - theta_goal) < 0 */
    return (weak || pushed_back) && f->obstacles > 0;
}

/* The APF heading is within 90 degrees of the robot's and no ray within 45 degrees of it sees an
   obstacle within avoid_range: for a ray u, F.u >= 0 and 2 (F.u)^2 >= |F|^2. */
static int clear(const fapf_t *s, const apf_obs_t *obs, const apf_force_t *f)
{
    if (f->x < 0.0f)
        return 0;
    float along[IR_COUNT] = {f->x, APF_HALF_SQRT2 * (f->x - f->y), -f->y,
                             APF_HALF_SQRT2 * (f->x + f->y), f->y}; /* F.u per ray */
    float squared = (1.0f - 2e-6f) * (f->x * f->x + f->y * f->y); /* 45 degrees + 1e-6 rad */
    for (uint8_t i = 0; i < IR_COUNT; i++)
        if (obs->ir[i] < s->range_mm && along[i] >= 0.0f && 2.0f * along[i] * along[i] >= squared)
            return 0;
    return 1;
}

/* The APF force, computed at its first use in a step. */
static const apf_force_t *force(fapf_t *s, const float p[PARAM_COUNT], const apf_obs_t *obs,
                                const apf_goal_t *goal, apf_force_t *f, uint8_t *done)
{
    if (!*done)
        apf_force(p, &s->apf, obs, goal, f);
    *done = 1;
    return f;
}

void fapf_plan(fapf_t *s, const float p[PARAM_COUNT], const apf_obs_t *obs, fapf_out_t *out)
{
    apf_goal_t goal;
    apf_force_t f;
    uint8_t done = 0;
    apf_goal(obs, &goal);
    const uint16_t *ir = obs->ir;
    uint16_t right = min_mm(ir[1], ir[2]), left = min_mm(ir[3], ir[4]);
    q16_t front = normalised(s, ir[0]);
    float risk = avoid_risk(front, normalised(s, min_mm(left, right)));
    if (s->side == 0 &&
        (risk >= p[PARAM_TRIGGER_RISK] || stuck(p, force(s, p, obs, &goal, &f, &done)))) {
        int8_t side = open_side(left, right);
        s->side = side ? side : apf_side(force(s, p, obs, &goal, &f, &done));
        s->start_distance = goal.distance;
        s->hold = obs->theta;
    }
    if (s->side != 0 && goal.distance < s->start_distance - p[PARAM_LEAVE_MARGIN] &&
        risk < p[PARAM_RELEASE_RISK] && clear(s, obs, force(s, p, obs, &goal, &f, &done)))
        s->side = 0;
    /* the held heading moves at the fuzzy turn rate, at most 90 degrees ahead of the robot */
    float turn = 0.0f, speed = 0.0f;
    if (s->side != 0) {
        q16_t followed = normalised(s, s->side > 0 ? right : left);
        turn = avoid_turn(front, followed);
        speed = avoid_speed(front, followed);
    }
    float lead = wrap_angle(s->hold + (float)s->side * turn * s->turn_step - obs->theta);
    lead = lead > PI_F / 2 ? PI_F / 2 : (lead < -PI_F / 2 ? -PI_F / 2 : lead);
    s->hold = wrap_angle(obs->theta + lead);
    if (s->side != 0) {
        out->theta = s->hold;
        float c = cosf(lead);
        out->v = apf_brake(p, &s->apf, obs, speed * p[PARAM_V_MAX] * (c > 0.0f ? c : 0.0f));
    } else { /* in APF mode since the start of the step, or just left avoidance: f is set */
        out->theta = apf_heading(obs, &f);
        out->v = apf_brake(p, &s->apf, obs, apf_speed(p, &f));
    }
    out->risk = risk;
}
