#include "apf.h"

#include <math.h>

#define MIN_DISTANCE 0.02f /* m; repulsion is evaluated no closer than this */

/* cos and sin of {0, -pi/4, -pi/2, pi/4, pi/2}: one rotation by the heading gives every ray. */
const float apf_ir_cos[IR_COUNT] = {1.0f, 0.70710678f, 0.0f, 0.70710678f, 0.0f};
const float apf_ir_sin[IR_COUNT] = {0.0f, -0.70710678f, -1.0f, 0.70710678f, 1.0f};

void apf_plan(const float p[PARAM_COUNT], const apf_obs_t *obs, apf_out_t *out)
{
    float gx = obs->goal_x - obs->x, gy = obs->goal_y - obs->y;
    float d_goal = sqrtf(gx * gx + gy * gy);
    d_goal = d_goal > 1e-9f ? d_goal : 1e-9f;
    float eta = p[PARAM_ETA], n = p[PARAM_N], inv_d0 = 1.0f / p[PARAM_D0];
    float goal_factor = n == 2.0f ? d_goal : powf(d_goal, n - 1.0f); /* d_goal^(n-1); powf is slow */
    float to_goal = 0.0f, ax = 0.0f, ay = 0.0f; /* goal-ward repulsion, sum of push-aways */
    uint8_t count = 0;
    for (int i = 0; i < IR_COUNT; i++) {
        float r = obs->ir[i];
        if (!(r < APF_IR_MAX && r < p[PARAM_D0]))
            continue; /* nothing seen, or beyond the influence distance */
        float d = r > MIN_DISTANCE ? r : MIN_DISTANCE;
        float inv_d = 1.0f / d;
        float gap = inv_d - inv_d0, push = eta * gap;
        float away = push * goal_factor * d_goal * inv_d * inv_d;
        to_goal += 0.5f * n * push * gap * goal_factor;
        /* unit vector robot -> obstacle point: the ray direction rotated by the heading */
        ax += away * (obs->cos_theta * apf_ir_cos[i] - obs->sin_theta * apf_ir_sin[i]);
        ay += away * (obs->sin_theta * apf_ir_cos[i] + obs->cos_theta * apf_ir_sin[i]);
        count++;
    }
    float d_att = d_goal < p[PARAM_D_STAR] ? d_goal : p[PARAM_D_STAR];
    float pull = (p[PARAM_ZETA] * d_att + to_goal) / d_goal;
    float fx = pull * gx - ax, fy = pull * gy - ay;
    float magnitude = sqrtf(fx * fx + fy * fy);
    float speed = p[PARAM_SPEED_GAIN] * magnitude;
    speed = speed < p[PARAM_V_MAX] ? speed : p[PARAM_V_MAX];
    /* slowed by cos(heading error) = F . (cos theta, sin theta) / |F|, never below 0;
       with F = 0 the heading is atan2(0, 0) = 0 */
    float along = magnitude > 0.0f ? (fx * obs->cos_theta + fy * obs->sin_theta) / magnitude
                                   : obs->cos_theta;
    out->v = speed * (along > 0.0f ? along : 0.0f);
    out->theta = atan2f(fy, fx);
    out->fx = fx;
    out->fy = fy;
    out->force = magnitude;
    out->obstacles = count;
}
