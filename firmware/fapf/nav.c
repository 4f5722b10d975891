#include "nav.h"

#include <string.h>

void nav_configure(nav_t *n, const float p[PARAM_COUNT], float dt)
{
    fapf_configure(&n->planner, p, dt);
    fuzzy_ctl_configure(&n->control, p, dt);
    n->keep = p[PARAM_VELOCITY_FILTER];
    n->per_metre = (1.0f - n->keep) / dt;
    n->inv_tau = 1.0f / p[PARAM_TAU_MAX];
}

void nav_start(nav_t *n, const float p[PARAM_COUNT], int rebuild)
{
    if (rebuild)
        fuzzy_ctl_build(&n->control, p);
    fuzzy_ctl_reset(&n->control);
    fapf_reset(&n->planner);
    n->v = 0.0f;
}

void nav_step(nav_t *n, const float p[PARAM_COUNT], const pose_t *pose,
              const uint16_t ir_mm[IR_COUNT], float goal_x, float goal_y, float moved,
              float duty[2])
{
    n->v = n->keep * n->v + n->per_metre * moved;
    apf_obs_t obs = {pose->x, pose->y, pose->theta, pose->cos_theta, pose->sin_theta,
                     {0}, goal_x, goal_y};
    memcpy(obs.ir, ir_mm, sizeof obs.ir);
    fapf_plan(&n->planner, p, &obs, &n->ref);
    float torque[2];
    fuzzy_ctl_step(&n->control, p, n->ref.v, n->ref.theta, n->v, pose->theta, torque);
    duty[0] = torque[0] * n->inv_tau;
    duty[1] = torque[1] * n->inv_tau;
}
