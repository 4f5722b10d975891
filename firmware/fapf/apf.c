#include "apf.h"

#include <math.h>

#define MIN_DISTANCE 0.02f /* m; repulsion is evaluated no closer than this */
#define HALF_SQRT2 0.70710678f

/* cos and sin of {0, -pi/4, -pi/2, pi/4, pi/2}: one rotation by the heading gives every ray. */
const float apf_ir_cos[IR_COUNT] = {1.0f, HALF_SQRT2, 0.0f, HALF_SQRT2, 0.0f};
const float apf_ir_sin[IR_COUNT] = {0.0f, -HALF_SQRT2, -1.0f, HALF_SQRT2, 1.0f};

float apf_plan_goal(const float p[PARAM_COUNT], const apf_obs_t *obs, apf_out_t *out)
{
    float gx = obs->goal_x - obs->x, gy = obs->goal_y - obs->y;
    float d_goal = sqrtf(gx * gx + gy * gy);
    d_goal = d_goal > 1e-9f ? d_goal : 1e-9f;
    float n = p[PARAM_N], d0 = p[PARAM_D0], inv_d0 = 1.0f / d0;
    /* d_goal^(n-1); powf is slow */
    float goal_factor = n == 2.0f ? d_goal : (n == 1.0f ? 1.0f : powf(d_goal, n - 1.0f));
    /* Per ray i with gap g = 1/d - 1/d0 the repulsion pushes by eta g gf d_goal / d^2 away from
       the obstacle and by n/2 eta g^2 gf towards the goal: sum w = g / d^2 per ray and g^2, and
       apply the common factors and the heading rotation once. */
    float w[IR_COUNT], squares = 0.0f;
    uint8_t count = 0;
    for (uint8_t i = 0; i < IR_COUNT; i++) {
        float r = obs->ir[i];
        w[i] = 0.0f;
        if (!(r < APF_IR_MAX && r < d0))
            continue; /* nothing seen, or beyond the influence distance */
        float d = r > MIN_DISTANCE ? r : MIN_DISTANCE;
        float inv_d = 1.0f / d;
        float gap = inv_d - inv_d0;
        w[i] = gap * inv_d * inv_d;
        squares += gap * gap;
        count++;
    }
    float eta_gf = p[PARAM_ETA] * goal_factor, ax = 0.0f, ay = 0.0f;
    if (count) {
        /* robot frame: S1 ahead, S3 right, S5 left, S2 and S4 at -45 and +45 degrees */
        float rx = w[0] + HALF_SQRT2 * (w[1] + w[3]), ry = w[4] - w[2] + HALF_SQRT2 * (w[3] - w[1]);
        float k = eta_gf * d_goal;
        ax = k * (obs->cos_theta * rx - obs->sin_theta * ry);
        ay = k * (obs->sin_theta * rx + obs->cos_theta * ry);
    }
    float to_goal = 0.5f * n * eta_gf * squares;
    float d_att = d_goal < p[PARAM_D_STAR] ? d_goal : p[PARAM_D_STAR];
    float pull = (p[PARAM_ZETA] * d_att + to_goal) / d_goal;
    float fx = pull * gx - ax, fy = pull * gy - ay;
    float magnitude = sqrtf(fx * fx + fy * fy);
    /* speed = min(gain |F|, v_max), slowed by cos(heading error) = F . (cos theta, sin theta) / |F|,
       never below 0; with F = 0 the heading is atan2(0, 0) = 0 */
    float gain = p[PARAM_SPEED_GAIN], v_max = p[PARAM_V_MAX];
    float v;
    if (magnitude > 0.0f) {
        float dot = fx * obs->cos_theta + fy * obs->sin_theta;
        if (!(dot > 0.0f))
            v = 0.0f;
        else if (gain * magnitude < v_max)
            v = gain * dot; /* gain |F| x dot / |F| */
        else
            v = v_max * dot / magnitude;
    }
    else
        v = 0.0f; /* speed 0 */
    out->v = v;
    out->theta = atan2f(fy, fx);
    out->fx = fx;
    out->fy = fy;
    out->force = magnitude;
    out->obstacles = count;
    return d_goal;
}

void apf_plan(const float p[PARAM_COUNT], const apf_obs_t *obs, apf_out_t *out)
{
    (void)apf_plan_goal(p, obs, out);
}
