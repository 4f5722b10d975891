#include "fapf.h"

#include <math.h>

#include "avoidance.h"
#include "odometry.h"

#define PI_F 3.14159265f
#define TIE 0.05f /* m or rad: readings closer than this count as equal when choosing a side */

static float minf(float a, float b) { return a < b ? a : b; }
static float sign(float v) { return v > 0.0f ? 1.0f : (v < 0.0f ? -1.0f : 0.0f); }

void fapf_reset(fapf_t *s)
{
    s->side = 0;
    s->start_distance = INFINITY;
    s->hold = 0.0f;
}

/* The more open side; on a tie the side the APF points to; on a tie again, left. */
static int8_t open_side(float left, float right, float towards_apf)
{
    if (fabsf(left - right) > TIE)
        return (int8_t)sign(left - right);
    return fabsf(towards_apf) > TIE ? (int8_t)sign(towards_apf) : 1;
}

/* The APF heading is within 90 degrees of the robot's and no ray within 45 degrees of it sees an
   obstacle within avoid_range. */
static int clear(const float p[PARAM_COUNT], const apf_obs_t *obs, float towards_apf)
{
    static const float ray[IR_COUNT] = {0.0f, -PI_F / 4, -PI_F / 2, PI_F / 4, PI_F / 2};
    if (fabsf(towards_apf) > PI_F / 2)
        return 0;
    for (int i = 0; i < IR_COUNT; i++)
        if (obs->ir[i] < p[PARAM_AVOID_RANGE] && fabsf(wrap_angle(ray[i] - towards_apf)) <= PI_F / 4 + 1e-6f)
            return 0;
    return 1;
}

void fapf_plan(fapf_t *s, const float p[PARAM_COUNT], const apf_obs_t *obs, float dt,
               fapf_out_t *out)
{
    apf_out_t apf;
    float d_goal = apf_plan_goal(p, obs, &apf);
    const float *ir = obs->ir;
    float scale = 1.0f / p[PARAM_AVOID_RANGE];
    float front = minf(ir[0] * scale, 1.0f);
    float right = minf(ir[1], ir[2]), left = minf(ir[3], ir[4]);
    float gx = obs->goal_x - obs->x, gy = obs->goal_y - obs->y;
    float risk = avoid_risk(front, minf(minf(left, right) * scale, 1.0f));
    float pull = p[PARAM_ZETA] * minf(d_goal, p[PARAM_D_STAR]);
    int pushed_back = apf.fx * gx + apf.fy * gy < 0.0f; /* cos(theta_F - theta_goal) < 0 */
    int weak = apf.force < p[PARAM_STUCK_RATIO] * pull;
    int stuck = (weak || pushed_back) && apf.obstacles > 0;
    float towards_apf = wrap_angle(apf.theta - obs->theta);
    if (s->side == 0 && (risk >= p[PARAM_TRIGGER_RISK] || stuck)) {
        s->side = open_side(left, right, towards_apf);
        s->start_distance = d_goal;
        s->hold = obs->theta;
    }
    if (s->side != 0 && d_goal < s->start_distance - p[PARAM_LEAVE_MARGIN] &&
        risk < p[PARAM_RELEASE_RISK] && clear(p, obs, towards_apf))
        s->side = 0;
    /* the held heading moves at the fuzzy turn rate, at most 90 degrees ahead of the robot */
    float turn = 0.0f, speed = 0.0f;
    if (s->side != 0) {
        float followed = minf((s->side > 0 ? right : left) * scale, 1.0f);
        turn = avoid_turn(front, followed);
        speed = avoid_speed(front, followed);
    }
    float lead = wrap_angle(s->hold + (float)s->side * turn * p[PARAM_TURN_RATE] * dt - obs->theta);
    lead = lead > PI_F / 2 ? PI_F / 2 : (lead < -PI_F / 2 ? -PI_F / 2 : lead);
    s->hold = wrap_angle(obs->theta + lead);
    if (s->side != 0) {
        float c = cosf(lead);
        out->theta = s->hold;
        out->v = speed * p[PARAM_V_MAX] * (c > 0.0f ? c : 0.0f);
    } else {
        out->theta = apf.theta;
        out->v = apf.v;
    }
    out->risk = risk;
}
