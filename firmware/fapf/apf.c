#include "apf.h"

#include <math.h>

#include "flash.h"
#include "odometry.h"

/* 1 / d in 1/m for every reading the IR curve can give below its range (IR_MIN_MM ..
   IR_MAX_MM - 1), in flash: the five divisions would cost 2,500 cycles a step on the AVR. Never
   below 0.1 m, so the plugin's 0.02 m floor (MIN_DISTANCE) is never reached. */
#define R(mm) (1000.0f / (mm))
#define R10(mm) R(mm), R(mm + 1), R(mm + 2), R(mm + 3), R(mm + 4), R(mm + 5), R(mm + 6), R(mm + 7), \
                R(mm + 8), R(mm + 9)
#define R100(mm) R10(mm), R10(mm + 10), R10(mm + 20), R10(mm + 30), R10(mm + 40), R10(mm + 50), \
                 R10(mm + 60), R10(mm + 70), R10(mm + 80), R10(mm + 90)
static const float inverse_mm[IR_MAX_MM - IR_MIN_MM] FLASH = {
    R100(100), R100(200), R100(300), R100(400), R100(500), R100(600), R100(700),
};

void apf_configure(apf_config_t *c, const float p[PARAM_COUNT])
{
    float d0_mm = ceilf(1000.0f * p[PARAM_D0]); /* mm < d0_mm exactly when mm / 1000 < d0 */
    c->inv_d0 = 1.0f / p[PARAM_D0];
    c->d0_mm = d0_mm < IR_MAX_MM ? (uint16_t)d0_mm : IR_MAX_MM;
    c->half_n_eta = 0.5f * p[PARAM_N] * p[PARAM_ETA];
    c->brake = 2.0f * p[PARAM_BRAKE_FRACTION] * p[PARAM_ACCEL_MAX];
}

void apf_goal(const apf_obs_t *obs, apf_goal_t *goal)
{
    float gx = obs->goal_x - obs->x, gy = obs->goal_y - obs->y;
    float d = sqrtf(gx * gx + gy * gy);
    goal->distance = d > 1e-9f ? d : 1e-9f;
    goal->x = gx;
    goal->y = gy;
}

void apf_force(const float p[PARAM_COUNT], const apf_config_t *c, const apf_obs_t *obs,
               const apf_goal_t *goal, apf_force_t *f)
{
    float d_goal = goal->distance, n = p[PARAM_N];
    /* d_goal^(n-1); powf is slow */
    float goal_factor = n == 2.0f ? d_goal : (n == 1.0f ? 1.0f : powf(d_goal, n - 1.0f));
    /* Per ray i with gap g = 1/d - 1/d0 the repulsion pushes by eta g gf d_goal / d^2 away from
       the obstacle and by n/2 eta g^2 gf towards the goal: sum w = g / d^2 per ray and g^2, and
       apply the common factors once. */
    float w[IR_COUNT], squares = 0.0f;
    uint8_t count = 0;
    for (uint8_t i = 0; i < IR_COUNT; i++) {
        uint16_t mm = obs->ir[i];
        w[i] = 0.0f;
        if (mm >= c->d0_mm)
            continue; /* nothing seen, or beyond the influence distance */
        float inv_d = flash_float(&inverse_mm[(mm > IR_MIN_MM ? mm : IR_MIN_MM) - IR_MIN_MM]);
        float gap = inv_d - c->inv_d0;
        w[i] = gap * inv_d * inv_d;
        squares += gap * gap;
        count++;
    }
    float rx = 0.0f, ry = 0.0f, k = 0.0f;
    if (count) { /* S1 ahead, S3 right, S5 left, S2 and S4 at -45 and +45 degrees */
        rx = w[0] + APF_HALF_SQRT2 * (w[1] + w[3]);
        ry = w[4] - w[2] + APF_HALF_SQRT2 * (w[3] - w[1]);
        k = p[PARAM_ETA] * goal_factor * d_goal;
    }
    float d_att = d_goal < p[PARAM_D_STAR] ? d_goal : p[PARAM_D_STAR];
    f->attraction = p[PARAM_ZETA] * d_att;
    float pull = (f->attraction + c->half_n_eta * goal_factor * squares) / d_goal;
    f->goal_x = obs->cos_theta * goal->x + obs->sin_theta * goal->y;
    f->goal_y = obs->cos_theta * goal->y - obs->sin_theta * goal->x;
    f->x = pull * f->goal_x - k * rx;
    f->y = pull * f->goal_y - k * ry;
    f->obstacles = count;
}

float apf_heading(const apf_obs_t *obs, const apf_force_t *f)
{
    if (f->x == 0.0f && f->y == 0.0f)
        return 0.0f; /* atan2(0, 0) */
    return wrap_angle(obs->theta + atan2f(f->y, f->x));
}

float apf_speed(const float p[PARAM_COUNT], const apf_force_t *f)
{
    float gain = p[PARAM_SPEED_GAIN], v_max = p[PARAM_V_MAX];
    if (!(f->x > 0.0f))
        return 0.0f; /* facing away, or no force */
    float squared = f->x * f->x + f->y * f->y;
    if (gain * gain * squared < v_max * v_max)
        return gain * f->x; /* gain |F| x cos = gain |F| x F_x / |F| */
    return v_max * f->x / sqrtf(squared);
}

float apf_brake(const float p[PARAM_COUNT], const apf_config_t *c, const apf_obs_t *obs, float v)
{
    if (c->brake == 0.0f || v == 0.0f)
        return v;
    const uint16_t *ir = obs->ir; /* S1, and S2 and S4 at 45 degrees */
    uint16_t ahead = ir[0] < ir[1] ? ir[0] : ir[1];
    ahead = ahead < ir[3] ? ahead : ir[3];
    float room = 0.001f * (float)ahead - p[PARAM_STOP_DISTANCE];
    float limit = c->brake * (room > 0.0f ? room : 0.0f); /* squared */
    return v * v <= limit ? v : sqrtf(limit);
}

void apf_plan(const float p[PARAM_COUNT], const apf_config_t *c, const apf_obs_t *obs,
              apf_out_t *out)
{
    apf_goal_t goal;
    apf_force_t f;
    apf_goal(obs, &goal);
    apf_force(p, c, obs, &goal, &f);
    out->v = apf_brake(p, c, obs, apf_speed(p, &f));
    out->theta = apf_heading(obs, &f);
    out->force = sqrtf(f.x * f.x + f.y * f.y);
    out->obstacles = f.obstacles;
}
