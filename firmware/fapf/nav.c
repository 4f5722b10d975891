#include "nav.h"

#include <math.h>

void nav_start(nav_t *n, const float p[PARAM_COUNT], int rebuild)
{
    if (rebuild)
        fuzzy_ctl_build(&n->control, p);
    fuzzy_ctl_reset(&n->control);
    fapf_reset(&n->planner);
    n->v = 0.0f;
}

void nav_step(nav_t *n, const float p[PARAM_COUNT], const pose_t *pose,
              const uint16_t ir_mm[IR_COUNT], float goal_x, float goal_y, float moved, float dt,
              float duty[2])
{
    float keep = p[PARAM_VELOCITY_FILTER];
    n->v = keep * n->v + (1.0f - keep) * moved / dt;
    apf_obs_t obs = {pose->x, pose->y, pose->theta, pose->cos_theta, pose->sin_theta,
                     {0}, goal_x, goal_y};
    for (int i = 0; i < IR_COUNT; i++)
        obs.ir[i] = 0.001f * (float)ir_mm[i];
    fapf_plan(&n->planner, p, &obs, dt, &n->ref);
    float torque[2];
    fuzzy_ctl_step(&n->control, p, n->ref.v, n->ref.theta, n->v, pose->theta, dt, torque);
    float inv_tau = 1.0f / p[PARAM_TAU_MAX];
    duty[0] = torque[0] * inv_tau;
    duty[1] = torque[1] * inv_tau;
}
