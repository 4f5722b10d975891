/* The two fuzzy PD motion controllers (plugins/controllers/fuzzy.py): velocity and azimuth.

   E = sat(k_e e), DE = sat(k_de de / dt) with e = v_ref - v and e = wrap(theta_ref - theta)
   (de by backward difference, 0 on the first step), u = k_u FLC(E, DE); wheel torques
   u_r = u_v + u_theta, u_l = u_v - u_theta, saturated at tau_max with the forward part first
   (fapf_core/mathutil.py, mix_saturated). */
#ifndef FAPF_FUZZY_CTL_H
#define FAPF_FUZZY_CTL_H

#include <stdint.h>

#include "flc.h"
#include "params.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    flc_t velocity, azimuth;
    float gain[2][2];  /* per FLC: its Q15 input per unit of error and of change of error per step */
    float previous[2]; /* last velocity and heading errors */
    uint8_t started;   /* previous is valid */
} fuzzy_ctl_t;

/* Builds both FLCs' tables from the shape parameters and the steepness (0.33 s on the AVR). */
void fuzzy_ctl_build(fuzzy_ctl_t *c, const float p[PARAM_COUNT]);

/* Derives the gains from the parameters, for control periods of dt seconds. */
void fuzzy_ctl_configure(fuzzy_ctl_t *c, const float p[PARAM_COUNT], float dt);

/* Forgets the last errors: the next step has no change of error. */
void fuzzy_ctl_reset(fuzzy_ctl_t *c);

/* Wheel torques (N m), right then left, for one control period. */
void fuzzy_ctl_step(fuzzy_ctl_t *c, const float p[PARAM_COUNT], float v_ref, float theta_ref,
                    float v, float theta, float torque[2]);

#ifdef __cplusplus
}
#endif

#endif
