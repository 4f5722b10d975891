/* The FAPF's fuzzy avoidance layer (plugins/planners/avoidance.py): three 3x3 Mamdani systems on
   distances normalised by the avoidance range. Inputs Near / Medium / Far (trapezoid, triangle,
   trapezoid over [0, 1]), min AND, max aggregation, centroid.

   Exact but for the grid and the fixed point: the output labels are triangles whose neighbours
   cross at half height and never overlap further, so the aggregated set max(A1..Ak) of clipped
   triangles is sum(Ai) - sum over neighbours of min(Ai, Ai+1), each a clipped triangle in closed
   form, summed in Q14 (q16.h). The Python centroid sums the same set on a 201-point grid
   (trapezoid rule); they differ by less than 0.1 % of the output range. */
#ifndef FAPF_AVOIDANCE_H
#define FAPF_AVOIDANCE_H

#include "q16.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Distances are Q16 fractions of the avoidance range, at most 1. */

/* Collision risk in [0, 1] from the front distance and the nearer side distance. */
float avoid_risk(q16_t front, q16_t nearer);

/* Turn away from the followed obstacle (rad, -pi/8 .. pi/2) from the front and followed-side
   distances. */
float avoid_turn(q16_t front, q16_t followed);

/* Speed factor (0 .. 1) while following. */
float avoid_speed(q16_t front, q16_t followed);

#ifdef __cplusplus
}
#endif

#endif
