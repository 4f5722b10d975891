#include "odometry.h"

#include <math.h>

#define PI_F 3.14159265f

float wrap_angle(float a)
{
    if (fabsf(a) > 4.0f * PI_F) /* a SET_POSE may carry any float: beyond 2^25 subtracting 2 pi
                                   changes nothing and the loops below would never end */
        a = fmodf(a, 2.0f * PI_F);
    while (a > PI_F)
        a -= 2.0f * PI_F;
    while (a <= -PI_F)
        a += 2.0f * PI_F;
    return a;
}

/* One trigonometric call: the smaller of cos and sin in magnitude (at most 1/sqrt(2)) directly,
   the other as sqrt(1 - x^2) >= 1/sqrt(2), which float rounding leaves exact to an ulp or two; a
   sqrt costs a quarter of a sin on the AVR. */
void odometry_set_heading(pose_t *pose, float theta)
{
    float a = wrap_angle(theta), magnitude = fabsf(a);
    pose->theta = a;
    if (magnitude < PI_F / 4 || magnitude > 3 * PI_F / 4) { /* |sin| < |cos| */
        float s = sinf(a), c = sqrtf(1.0f - s * s);
        pose->sin_theta = s;
        pose->cos_theta = magnitude < PI_F / 2 ? c : -c;
    } else {
        float c = cosf(a), s = sqrtf(1.0f - c * c);
        pose->cos_theta = c;
        pose->sin_theta = a < 0.0f ? -s : s;
    }
}

void odometry_update(pose_t *pose, int32_t d_right, int32_t d_left, float metres_per_count,
                     float inv_track)
{
    if (d_right != d_left) /* else the heading and its cos and sin stay */
        odometry_set_heading(pose, pose->theta + metres_per_count * (float)(d_right - d_left) * inv_track);
    if (d_right != -d_left) {
        float du = 0.5f * metres_per_count * (float)(d_right + d_left);
        pose->x += du * pose->cos_theta;
        pose->y += du * pose->sin_theta;
    }
}
