/* Dead reckoning from wheel encoder counts (reference/paper-notes.md section 9.3, Borenstein style).
   Standard math axes: theta = 0 along +x, counter-clockwise positive, wrapped to (-pi, pi]. */
#ifndef FAPF_ODOMETRY_H
#define FAPF_ODOMETRY_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    float x, y, theta; /* m, m, rad */
} pose_t;

/* Advances the pose by the counts each wheel turned since the last update.
   metres_per_count = 2 pi r / counts per revolution; track = distance between the wheels. */
void odometry_update(pose_t *pose, int32_t d_right, int32_t d_left, float metres_per_count, float track);

float wrap_angle(float a);

#ifdef __cplusplus
}
#endif

#endif
