/* The modified artificial potential field from the IR readings (plugins/planners/apf.py,
   ModifiedAPF with knowledge = "sensors", aggregate = "sum"): conic/quadratic attraction, Ge-Cui
   repulsion scaled by d_goal^n from every sensed point within d0, and the braking-aware speed
   limit. Forces are computed in the robot frame (x ahead, y to the left), where the rays have
   fixed directions and cos(heading error) is the x component. */
#ifndef FAPF_APF_H
#define FAPF_APF_H

#include <stdint.h>

#include "ir.h"
#include "params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Rays S1 ahead, S2 and S3 right at 45 and 90 degrees, S4 and S5 left: the diagonal ones' cos. */
#define APF_HALF_SQRT2 0.70710678f

typedef struct {
    float x, y, theta; /* odometry pose */
    float cos_theta, sin_theta;
    uint16_t ir[IR_COUNT]; /* mm as ir_distance_mm gives them, IR_MAX_MM: nothing seen */
    float goal_x, goal_y;
} apf_obs_t;

/* Constants of the step that follow from the parameters (apf_configure). */
typedef struct {
    float inv_d0;     /* 1 / d0 */
    uint16_t d0_mm;   /* readings below this many mm repel: within d0 and the IR range */
    float half_n_eta; /* n eta / 2 */
    float brake;      /* 2 brake_fraction accel_max: the squared speed per metre of room; 0: none */
} apf_config_t;

/* The goal relative to the robot. */
typedef struct {
    float distance; /* at least 1e-9 m */
    float x, y;     /* world frame */
} apf_goal_t;

typedef struct {
    float x, y;         /* net force, robot frame */
    float goal_x, goal_y; /* the goal, robot frame */
    float attraction;   /* its attractive magnitude, zeta min(d_goal, d_star) */
    uint8_t obstacles;  /* sensed points within d0 */
} apf_force_t;

typedef struct {
    float v, theta;    /* reference speed and heading */
    float force;       /* |F| */
    uint8_t obstacles;
} apf_out_t;

void apf_configure(apf_config_t *c, const float p[PARAM_COUNT]);

void apf_goal(const apf_obs_t *obs, apf_goal_t *goal);

void apf_force(const float p[PARAM_COUNT], const apf_config_t *c, const apf_obs_t *obs,
               const apf_goal_t *goal, apf_force_t *f);

/* The heading of the force: atan2 of its world-frame components. */
float apf_heading(const apf_obs_t *obs, const apf_force_t *f);

/* min(v_max, speed_gain |F|) max(cos(heading error), 0), braking limit not applied. */
float apf_speed(const float p[PARAM_COUNT], const apf_force_t *f);

/* min(v, sqrt(brake (ahead - stop_distance))), ahead the nearest reading within 45 degrees of the
   heading. */
float apf_brake(const float p[PARAM_COUNT], const apf_config_t *c, const apf_obs_t *obs, float v);

/* The whole reference, as ModifiedAPF.plan. */
void apf_plan(const float p[PARAM_COUNT], const apf_config_t *c, const apf_obs_t *obs,
              apf_out_t *out);

#ifdef __cplusplus
}
#endif

#endif
