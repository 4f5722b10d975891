#include "fuzzy_ctl.h"

#include <math.h>
#include <string.h>

#include "odometry.h"

/* v clipped to [-limit, limit], limit >= 0. The magnitudes are compared as integers (non-negative
   floats order as their bits): a few cycles on the AVR, where a float compare is a library call. */
static float clip(float v, float limit)
{
    uint32_t bits, bound;
    memcpy(&bits, &v, sizeof bits);
    memcpy(&bound, &limit, sizeof bound);
    if ((bits & 0x7FFFFFFFu) <= bound)
        return v;
    bound |= bits & 0x80000000u; /* the limit with the sign of v */
    memcpy(&v, &bound, sizeof v);
    return v;
}

/* sat(x) in Q15, for x already scaled by FLC_Q15 */
static int16_t saturate(float x) { return (int16_t)clip(x, FLC_Q15); }

/* The shape parameters of one variable: c3, r2, r1 follow each other in params.def. */
static flc_shape_t shape(const float p[PARAM_COUNT], int c3_index)
{
    flc_shape_t s = {p[c3_index], p[c3_index + 1], p[c3_index + 2]};
    return s;
}

void fuzzy_ctl_build(fuzzy_ctl_t *c, const float p[PARAM_COUNT])
{
    float steep = p[PARAM_STEEPNESS];
    flc_build(&c->velocity, shape(p, PARAM_VELOCITY_E_C3), shape(p, PARAM_VELOCITY_DE_C3),
              shape(p, PARAM_VELOCITY_U_C3), steep);
    flc_build(&c->azimuth, shape(p, PARAM_AZIMUTH_E_C3), shape(p, PARAM_AZIMUTH_DE_C3),
              shape(p, PARAM_AZIMUTH_U_C3), steep);
}

void fuzzy_ctl_configure(fuzzy_ctl_t *c, const float p[PARAM_COUNT], float dt)
{
    c->gain[0][0] = FLC_Q15 * p[PARAM_VELOCITY_K_E];
    c->gain[0][1] = FLC_Q15 * p[PARAM_VELOCITY_K_DE] / dt;
    c->gain[1][0] = FLC_Q15 * p[PARAM_AZIMUTH_K_E];
    c->gain[1][1] = FLC_Q15 * p[PARAM_AZIMUTH_K_DE] / dt;
}

void fuzzy_ctl_reset(fuzzy_ctl_t *c) { c->started = 0; }

void fuzzy_ctl_step(fuzzy_ctl_t *c, const float p[PARAM_COUNT], float v_ref, float theta_ref,
                    float v, float theta, float torque[2])
{
    float error[2] = {v_ref - v, wrap_angle(theta_ref - theta)};
    float change[2] = {0.0f, 0.0f};
    if (c->started) {
        change[0] = error[0] - c->previous[0];
        change[1] = wrap_angle(error[1] - c->previous[1]);
    }
    c->previous[0] = error[0];
    c->previous[1] = error[1];
    c->started = 1;
    float u_v = p[PARAM_VELOCITY_K_U] * flc_eval(&c->velocity, saturate(c->gain[0][0] * error[0]),
                                                 saturate(c->gain[0][1] * change[0]));
    float u_t = p[PARAM_AZIMUTH_K_U] * flc_eval(&c->azimuth, saturate(c->gain[1][0] * error[1]),
                                                saturate(c->gain[1][1] * change[1]));
    /* the turning part gets only the torque the forward (braking) part leaves free */
    float limit = p[PARAM_TAU_MAX];
    float forward = clip(u_v, limit);
    float spare = limit - fabsf(forward);
    float turning = clip(u_t, spare);
    torque[0] = forward + turning;
    torque[1] = forward - turning;
}
