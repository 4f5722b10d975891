"""Vectorised 2-D geometry: ray casting and nearest points against circles and line segments.

Every static shape of a scenario is reduced to circles (N, 3) = (x, y, r) and segments
(S, 4) = (x1, y1, x2, y2); polygons, walls and grid cells become their boundary segments.
Rays are given by their direction cosines and sines (B, K), which callers with a fixed sensor
layout get cheaply by rotating it (mathutil.rotate).  Per-circle arrays are (N, B), circles
first, so that reductions over the circles run along the long batch axis.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

Array = np.ndarray


def circle_gaps(points: Array, circles: Array) -> tuple[Array, Array, Array]:
    """Offsets point -> centre dx, dy (N, B) and signed surface distances (N, B) to circles."""
    dx = circles[:, 0:1] - points[:, 0]
    dy = circles[:, 1:2] - points[:, 1]
    gap = dx * dx
    gap += dy * dy
    np.sqrt(gap, out=gap)  # sqrt is vectorised, hypot is not
    gap -= circles[:, 2:3]
    return dx, dy, gap


def cast_circles(
    gaps: tuple[Array, Array, Array], cos: Array, sin: Array, radius: Array, max_range: Array
) -> Array:
    """Distance along rays (B, K) to the first circle hit, inf when missed or beyond max_range.

    `gaps` come from circle_gaps; a ray starting inside a circle hits at 0.  Only the
    (robot, circle) pairs whose surface is within max_range ((B,) or scalar) are cast: with a
    short sensor most circles are far from most robots, and the per-ray work is done for the
    near pairs alone.  Farther hits are reported as inf.
    """
    hit = np.full(cos.shape, np.inf)
    dx, dy, gap = gaps
    pairs = np.flatnonzero(gap <= max_range)  # 1-D nonzero is much cheaper than 2-D
    if len(pairs) == 0:
        return hit
    n, b = np.divmod(pairs, gap.shape[1])
    ox, oy, c, s = dx[n, b, None], dy[n, b, None], cos[b], sin[b]  # (P, 1), (P, K)
    proj = c * ox + s * oy  # distance along the ray to the centre's foot point
    miss = c * oy - s * ox  # perpendicular distance of the centre from the ray
    disc = radius[n, None] ** 2 - miss * miss
    root = np.sqrt(np.maximum(disc, 0.0))
    # the far crossing ahead means a hit; the near one behind means the ray starts inside
    pair_hit = np.where((disc >= 0) & (proj + root >= 0), np.maximum(proj - root, 0.0), np.inf)
    np.minimum.at(hit, b, pair_hit)
    return hit


def cast_segments(origin: Array, cos: Array, sin: Array, segments: Array) -> Array:
    """Distance along rays (B, K) from origin (B, 2) to the first segment crossed, inf if none."""
    ax = (segments[:, 0] - origin[:, 0:1])[:, None, :]  # (B, 1, S) origin -> segment start
    ay = (segments[:, 1] - origin[:, 1:2])[:, None, :]
    sx, sy = segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]  # (S,)
    dx, dy = cos[..., None], sin[..., None]  # (B, K, 1)
    denom = dx * sy - dy * sx  # d x s, (B, K, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ax * sy - ay * sx) / denom
        u = (ax * dy - ay * dx) / denom
    ok = (t >= 0) & (u >= -1e-9) & (u <= 1 + 1e-9) & (denom != 0)  # shared corners hit
    return np.where(ok, t, np.inf).min(axis=2)


def scan(
    origin: Array,
    cos: Array,
    sin: Array,
    circles: Array,
    segments: Array,
    max_range: Array | float = np.inf,
) -> tuple[Array, Array]:
    """Ranges (B, K) along rays (cos, sin) from origins (B, 2), and the origins' clearance (B,).

    One pass shares the circle distances between the rays and the clearance; ranges beyond
    max_range ((B,) or scalar) may be reported as inf.
    """
    gaps = circle_gaps(origin, circles)
    ranges = cast_circles(gaps, cos, sin, circles[:, 2], np.asarray(max_range))
    if len(segments):
        ranges = np.minimum(ranges, cast_segments(origin, cos, sin, segments))
    return ranges, _clearance(gaps, origin, segments)


def raycast(origin: Array, angles: Array, circles: Array, segments: Array) -> Array:
    """Range to the first obstacle along rays at absolute angles (B, K) from origin (B, 2)."""
    return scan(origin, np.cos(angles), np.sin(angles), circles, segments)[0]


def circle_distances(points: Array, circles: Array) -> tuple[Array, Array]:
    """Signed surface distance (B, N) from points (B, 2) to circles, and the nearest points."""
    delta = points[:, None, :] - circles[None, :, :2]
    norm = np.hypot(delta[..., 0], delta[..., 1])
    unit = delta / np.maximum(norm, 1e-12)[..., None]
    return norm - circles[None, :, 2], circles[None, :, :2] + unit * circles[None, :, 2:3]


def segment_distances(points: Array, segments: Array) -> tuple[Array, Array]:
    """Distance (B, S) from points (B, 2) to segments, and the nearest points (B, S, 2)."""
    start = segments[None, :, :2]
    s = segments[None, :, 2:] - start
    length2 = np.maximum((s * s).sum(axis=2), 1e-24)
    rel = points[:, None, :] - start
    u = np.clip((rel * s).sum(axis=2) / length2, 0.0, 1.0)
    nearest = start + u[..., None] * s
    delta = points[:, None, :] - nearest
    return np.hypot(delta[..., 0], delta[..., 1]), nearest


def clearance(points: Array, circles: Array, segments: Array) -> Array:
    """Distance (B,) from each point to the nearest obstacle surface (negative inside a circle)."""
    return _clearance(circle_gaps(points, circles), points, segments)


def _clearance(gaps: tuple[Array, Array, Array], points: Array, segments: Array) -> Array:
    """Clearance from precomputed circle gaps and the segments."""
    clear = gaps[2].min(axis=0, initial=np.inf)
    if len(segments):
        clear = np.minimum(clear, segment_distances(points, segments)[0].min(axis=1))
    return clear


def polygon_edges(polygon: Array) -> Array:
    """The edges (V, 4) of a closed polygon given by its vertices (V, 2) in order."""
    return np.hstack((polygon, np.roll(polygon, -1, axis=0)))


@dataclass(frozen=True)
class PolygonSet:
    """Closed polygons prepared for batched inside tests: bounding boxes and NaN-padded edges."""

    boxes: Array  # (P, 4) xmin, ymin, xmax, ymax
    edges: Array  # (P, L, 4) x1, y1, x2, y2 of each polygon's edges, NaN padded

    @classmethod
    def of(cls, polygons: Sequence[Array]) -> PolygonSet:
        """Prepare polygons given as vertex arrays (V, 2), in order, closed implicitly."""
        width = max((len(p) for p in polygons), default=0)
        edges = np.full((len(polygons), width, 4), np.nan)
        for i, poly in enumerate(polygons):
            edges[i, : len(poly)] = polygon_edges(poly)
        boxes = np.array([[*p.min(axis=0), *p.max(axis=0)] for p in polygons]).reshape(-1, 4)
        return cls(boxes, edges)

    def contains(self, points: Array) -> Array:
        """Whether each point (B, 2) lies inside any polygon (even-odd rule): (B,) bool.

        Only the (point, polygon) pairs within the polygon's bounding box run the edge test,
        so a robot among many obstacles costs a few calls, not a few per obstacle.
        """
        inside = np.zeros(len(points), dtype=bool)
        x, y, box = points[:, 0:1], points[:, 1:2], self.boxes
        near = (x >= box[:, 0]) & (x <= box[:, 2]) & (y >= box[:, 1]) & (y <= box[:, 3])
        point, polygon = np.nonzero(near)
        if len(point) == 0:
            return inside
        x1, y1, x2, y2 = np.moveaxis(self.edges[polygon], -1, 0)  # (K, L) each
        px, py = x[point], y[point]  # (K, 1)
        crosses = (y1 > py) != (y2 > py)  # NaN padding never crosses
        with np.errstate(divide="ignore", invalid="ignore"):
            xs = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
        odd = (np.sum(crosses & (px < xs), axis=1) % 2) == 1
        np.logical_or.at(inside, point, odd)
        return inside
