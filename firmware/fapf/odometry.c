#include "odometry.h"

#include <math.h>

#define PI_F 3.14159265f

float wrap_angle(float a)
{
    while (a > PI_F)
        a -= 2.0f * PI_F;
    while (a <= -PI_F)
        a += 2.0f * PI_F;
    return a;
}

void odometry_set_heading(pose_t *pose, float theta)
{
    pose->theta = wrap_angle(theta);
    pose->cos_theta = cosf(pose->theta);
    pose->sin_theta = sinf(pose->theta);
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
