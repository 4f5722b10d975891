/* FAPF-FC on board (MODE_ONBOARD): odometry pose and IR distances -> FAPF planner -> the two
   fuzzy PD controllers -> signed PWM duty, torque / tau_max. */
#ifndef FAPF_NAV_H
#define FAPF_NAV_H

#include <stdint.h>

#include "fapf.h"
#include "fuzzy_ctl.h"
#include "odometry.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    fapf_t planner;
    fuzzy_ctl_t control;
    float v;         /* low-passed speed from the encoders, m/s (as the serial robot's) */
    fapf_out_t ref;  /* the last reference, for tests */
    /* from the parameters (nav_configure) */
    float keep, per_metre; /* v = keep v + per_metre x metres moved in a period */
    float inv_tau;         /* 1 / tau_max */
} nav_t;

/* Derives the constants of a step from the parameters, for control periods of dt seconds: at
   start and after every parameter change (planner and controller gains apply at once). */
void nav_configure(nav_t *n, const float p[PARAM_COUNT], float dt);

/* A new run: planner, controllers and filter reset; the FLC tables are rebuilt from the current
   parameters when `rebuild` (fuzzy_ctl_build: 0.33 s on the AVR, during which the board is deaf). */
void nav_start(nav_t *n, const float p[PARAM_COUNT], int rebuild);

/* One control period in which the robot's centre moved `moved` metres; duty right, left. */
void nav_step(nav_t *n, const float p[PARAM_COUNT], const pose_t *pose,
              const uint16_t ir_mm[IR_COUNT], float goal_x, float goal_y, float moved,
              float duty[2]);

#ifdef __cplusplus
}
#endif

#endif
