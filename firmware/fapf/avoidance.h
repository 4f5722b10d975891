/* The FAPF's fuzzy avoidance layer (plugins/planners/avoidance.py): three 3x3 Mamdani systems on
   distances normalised by the avoidance range. Inputs Near / Medium / Far (trapezoid, triangle,
   trapezoid over [0, 1]), min AND, max aggregation, centroid.

   Exact but for the grid: the output labels are triangles whose neighbours cross at half height
   and never overlap further, so the aggregated set max(A1..Ak) of clipped triangles is
   sum(Ai) - sum over neighbours of min(Ai, Ai+1), each a clipped triangle in closed form. The
   Python centroid sums the same set on a 201-point grid (trapezoid rule); they differ by less
   than 0.1 % of the output range. */
#ifndef FAPF_AVOIDANCE_H
#define FAPF_AVOIDANCE_H

#ifdef __cplusplus
extern "C" {
#endif

/* Collision risk in [0, 1] from the front distance and the nearer side distance. */
float avoid_risk(float front, float nearer);

/* Turn away from the followed obstacle (rad, -pi/8 .. pi/2) from the front and followed-side
   distances. */
float avoid_turn(float front, float followed);

/* Speed factor (0 .. 1) while following. */
float avoid_speed(float front, float followed);

#ifdef __cplusplus
}
#endif

#endif
