"""Exact 2-D primitives of the simulated world: rays against circles and segments, nearest
points, point in polygon.

Compiled functions of numbers only (fapf_core.jit), which the world's queries (world_kernels.py,
cells.py) call per ray and per shape: a call that passes arrays costs reference counting, one
of scalars costs nothing once inlined.  A circle is (x, y, r), a segment (x1, y1, x2, y2);
polygons, walls and grid cells are reduced to their boundary segments.  Rays are unit
directions (c, s).  Distances use np.hypot: numba's math.hypot is the C library's, as numpy's
is, but CPython's (run with NUMBA_DISABLE_JIT) rounds differently.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .jit import kernel

Array = np.ndarray
#: a ray through the shared corner of two edges hits both (it must not slip between them)
CORNER = 1e-9


@kernel
def ray_circle(dx: float, dy: float, c: float, s: float, r: float) -> float:
    """Distance along the ray (c, s) to a circle of radius r whose centre lies (dx, dy) from
    the ray's origin; inf when missed, 0 when the ray starts inside."""
    proj = c * dx + s * dy  # distance along the ray to the centre's foot point
    miss = c * dy - s * dx  # perpendicular distance of the centre from the ray
    disc = r * r - miss * miss
    root = math.sqrt(max(disc, 0.0))
    # the far crossing ahead means a hit; the near one behind means the ray starts inside
    if disc >= 0 and proj + root >= 0:
        return max(proj - root, 0.0)
    return math.inf


@kernel
def ray_segment(
    ox: float, oy: float, c: float, s: float, x1: float, y1: float, x2: float, y2: float
) -> float:
    """Distance along the ray (c, s) from (ox, oy) to the segment (x1, y1)-(x2, y2), inf if
    missed."""
    ax, ay = x1 - ox, y1 - oy  # origin -> segment start
    sx, sy = x2 - x1, y2 - y1
    denom = c * sy - s * sx  # d x s
    along = ax * s - ay * c  # u * denom, u the crossing's place on the segment
    if denom == 0 or along * denom < -0.5 * denom * denom or along * denom > 1.5 * denom * denom:
        return math.inf  # parallel, or far beyond the segment's ends: no division needed
    t = (ax * sy - ay * sx) / denom
    u = along / denom
    if t >= 0 and u >= -CORNER and u <= 1 + CORNER:
        return t
    return math.inf


@kernel
def nearest_point(
    px: float, py: float, x1: float, y1: float, x2: float, y2: float
) -> tuple[float, float]:
    """The point of the segment (x1, y1)-(x2, y2) nearest to (px, py)."""
    sx, sy = x2 - x1, y2 - y1
    length2 = max(sx * sx + sy * sy, 1e-24)
    u = min(max(((px - x1) * sx + (py - y1) * sy) / length2, 0.0), 1.0)
    return x1 + u * sx, y1 + u * sy


@kernel
def nearest_offset(
    px: float, py: float, x1: float, y1: float, x2: float, y2: float
) -> tuple[float, float]:
    """The offset from the segment's nearest point to (px, py): its distance is the hypot."""
    nx, ny = nearest_point(px, py, x1, y1, x2, y2)
    return px - nx, py - ny


@kernel
def crosses(px: float, py: float, x1: float, y1: float, x2: float, y2: float) -> bool:
    """Whether the polygon edge (x1, y1)-(x2, y2) crosses the ray from (px, py) towards +x:
    an odd number of crossings means inside (even-odd rule)."""
    return (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1)


@kernel
def segment_distances(points: Array, segments: Array) -> Array:
    """Distance (P, S) from each point (P, 2) to each segment (S, 4): x1, y1, x2, y2."""
    out = np.empty((points.shape[0], segments.shape[0]))
    for i in range(points.shape[0]):
        px, py = points[i, 0], points[i, 1]
        for j in range(segments.shape[0]):
            x1, y1, x2, y2 = segments[j, 0], segments[j, 1], segments[j, 2], segments[j, 3]
            dx, dy = nearest_offset(px, py, x1, y1, x2, y2)
            out[i, j] = math.hypot(dx, dy)
    return out


def polygon_edges(polygons: Sequence[Array]) -> Array:
    """The edges (E, 4) of closed polygons, each given by its vertices (V, 2) in order: polygon
    after polygon, from each vertex to the next (from the last to the first)."""
    if len(polygons) == 0:
        return np.zeros((0, 4))
    vertices = np.concatenate(polygons)
    ends = np.cumsum([len(p) for p in polygons])
    following = np.arange(1, len(vertices) + 1)
    following[ends - 1] = np.concatenate(([0], ends[:-1]))
    return np.hstack((vertices, vertices[following]))
