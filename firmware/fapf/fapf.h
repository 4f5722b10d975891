/* The FAPF planner (plugins/planners/fapf.py): the modified APF plus the fuzzy avoidance layer.

   APF mode follows the APF. Avoidance starts when the fuzzy risk reaches trigger_risk, or when the
   APF is stuck near a sensed obstacle (|F| < stuck_ratio |F_att|, or F pointing away from the
   goal); it latches a side (the more open one), remembers the goal distance, and steers a held
   heading at the fuzzy turn rate and speed, under the APF's braking limit. It ends once the risk
   is below release_risk, the robot is leave_margin closer to the goal than at the start and the
   APF direction is clear. A reading of IR_MAX_MM saw nothing and counts as Far.

   The APF force is only computed when it is used: in APF mode and for the leave condition. */
#ifndef FAPF_FAPF_H
#define FAPF_FAPF_H

#include <stdint.h>

#include "apf.h"
#include "q16.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int8_t side;          /* 0 APF; +1 turns left (obstacle kept on the right), -1 right */
    float start_distance; /* goal distance where avoidance began */
    float hold;           /* reference heading while avoiding */
    /* from the parameters (fapf_configure) */
    apf_config_t apf;
    uint32_t range_scale; /* Q16 fraction of avoid_range per mm, times 4096 */
    uint16_t range_mm;    /* readings below this are within avoid_range */
    float turn_step;      /* turn_rate dt */
} fapf_t;

typedef struct {
    float v, theta; /* the reference for the motion controllers */
    float risk;
} fapf_out_t;

/* Derives the constants of the step from the parameters, for control periods of dt seconds. */
void fapf_configure(fapf_t *s, const float p[PARAM_COUNT], float dt);

void fapf_reset(fapf_t *s);

/* One planning step. */
void fapf_plan(fapf_t *s, const float p[PARAM_COUNT], const apf_obs_t *obs, fapf_out_t *out);

#ifdef __cplusplus
}
#endif

#endif
