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

void odometry_update(pose_t *pose, int32_t d_right, int32_t d_left, float metres_per_count, float track)
{
    float du_r = metres_per_count * (float)d_right;
    float du_l = metres_per_count * (float)d_left;
    float du = 0.5f * (du_r + du_l);
    pose->theta = wrap_angle(pose->theta + (du_r - du_l) / track);
    pose->x += du * cosf(pose->theta);
    pose->y += du * sinf(pose->theta);
}
