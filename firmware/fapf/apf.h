/* The modified artificial potential field from the IR readings (plugins/planners/apf.py,
   ModifiedAPF with knowledge = "sensors", aggregate = "sum"): conic/quadratic attraction, Ge-Cui
   repulsion scaled by d_goal^n from every sensed point within d0. */
#ifndef FAPF_APF_H
#define FAPF_APF_H

#include <stdint.h>

#include "ir.h"
#include "params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define APF_IR_MAX 0.8f /* m: a reading at or beyond this saw nothing (IR_MAX_MM) */

/* S1 front, S2, S3 right, S4, S5 left (rad from the heading), as the simulated robot. */
extern const float apf_ir_cos[IR_COUNT], apf_ir_sin[IR_COUNT];

typedef struct {
    float x, y, theta; /* odometry pose */
    float cos_theta, sin_theta;
    float ir[IR_COUNT]; /* m */
    float goal_x, goal_y;
} apf_obs_t;

typedef struct {
    float v, theta;     /* reference speed and heading */
    float fx, fy;       /* the net force */
    float force;        /* its magnitude */
    uint8_t obstacles;  /* sensed points within d0 */
} apf_out_t;

void apf_plan(const float p[PARAM_COUNT], const apf_obs_t *obs, apf_out_t *out);

/* The same; returns the goal distance (at least 1e-9 m). */
float apf_plan_goal(const float p[PARAM_COUNT], const apf_obs_t *obs, apf_out_t *out);

#ifdef __cplusplus
}
#endif

#endif
