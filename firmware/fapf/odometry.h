/* Dead reckoning from wheel encoder counts (reference/paper-notes.md section 9.3, Borenstein style).
   Standard math axes: theta = 0 along +x, counter-clockwise positive, wrapped to (-pi, pi]. */
#ifndef FAPF_ODOMETRY_H
#define FAPF_ODOMETRY_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    float x, y, theta;          /* m, m, rad */
    float cos_theta, sin_theta; /* of theta, for whoever needs them in the same step */
} pose_t;

/* Advances the pose by the counts each wheel turned since the last update.
   metres_per_count = 2 pi r / counts per revolution; inv_track = 1 / distance between the wheels. */
void odometry_update(pose_t *pose, int32_t d_right, int32_t d_left, float metres_per_count,
                     float inv_track);

/* Sets the heading (wrapped) and its cos and sin. */
void odometry_set_heading(pose_t *pose, float theta);

float wrap_angle(float a);

#ifdef __cplusplus
}
#endif

#endif
