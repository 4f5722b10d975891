/* The FAPF planner (plugins/planners/fapf.py): the modified APF plus the fuzzy avoidance layer.

   APF mode follows the APF. Avoidance starts when the fuzzy risk reaches trigger_risk, or when the
   APF is stuck near a sensed obstacle (|F| < stuck_ratio |F_att|, or F pointing away from the
   goal); it latches a side (the more open one), remembers the goal distance, and steers a held
   heading at the fuzzy turn rate and speed. It ends once the risk is below release_risk, the
   robot is leave_margin closer to the goal than at the start and the APF direction is clear. */
#ifndef FAPF_FAPF_H
#define FAPF_FAPF_H

#include <stdint.h>

#include "apf.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int8_t side;          /* 0 APF; +1 turns left (obstacle kept on the right), -1 right */
    float start_distance; /* goal distance where avoidance began */
    float hold;           /* reference heading while avoiding */
} fapf_t;

typedef struct {
    float v, theta; /* the reference for the motion controllers */
    float risk;
} fapf_out_t;

void fapf_reset(fapf_t *s);

/* One planning step of period dt (s). */
void fapf_plan(fapf_t *s, const float p[PARAM_COUNT], const apf_obs_t *obs, float dt,
               fapf_out_t *out);

#ifdef __cplusplus
}
#endif

#endif
