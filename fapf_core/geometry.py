"""Vectorised 2-D geometry: ray casting and nearest points against circles and line segments.

Every static shape of a scenario is reduced to circles (N, 3) = (x, y, r) and segments
(S, 4) = (x1, y1, x2, y2); polygons, walls and grid cells become their boundary segments.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray


def cast_circles(origin: Array, direction: Array, circles: Array) -> Array:
    """Distance along unit rays to the first circle hit, inf when missed.

    origin (B, 2), direction (B, K, 2) -> (B, K); a ray starting inside a circle hits at 0.
    """
    if len(circles) == 0:
        return np.full(direction.shape[:2], np.inf)
    oc = circles[None, :, :2] - origin[:, None, :]  # (B, N, 2)
    proj = np.einsum("bkd,bnd->bkn", direction, oc)  # (B, K, N)
    dist2 = np.einsum("bnd,bnd->bn", oc, oc)[:, None, :]
    r2 = (circles[:, 2] ** 2)[None, None, :]
    disc = r2 - (dist2 - proj * proj)
    root = np.sqrt(np.maximum(disc, 0.0))
    near = proj - root
    hit = np.where(dist2 <= r2, 0.0, np.where((disc >= 0) & (near >= 0), near, np.inf))
    return hit.min(axis=2)


def cast_segments(origin: Array, direction: Array, segments: Array) -> Array:
    """Distance along unit rays to the first segment crossed, inf when missed: (B, K)."""
    if len(segments) == 0:
        return np.full(direction.shape[:2], np.inf)
    a = segments[None, :, :2] - origin[:, None, :]  # (B, S, 2) from origin to segment start
    s = segments[:, 2:] - segments[:, :2]  # (S, 2)
    dx, dy = direction[..., 0:1], direction[..., 1:2]  # (B, K, 1)
    denom = dx * s[None, None, :, 1] - dy * s[None, None, :, 0]  # d x s, (B, K, S)
    ax, ay = a[:, None, :, 0], a[:, None, :, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ax * s[:, 1] - ay * s[:, 0]) / denom
        u = (ax * dy - ay * dx) / denom
    ok = (t >= 0) & (u >= -1e-9) & (u <= 1 + 1e-9) & (denom != 0)  # shared corners hit
    return np.where(ok, t, np.inf).min(axis=2)


def raycast(origin: Array, angles: Array, circles: Array, segments: Array) -> Array:
    """Range to the first obstacle along rays at absolute angles (B, K) from origin (B, 2)."""
    direction = np.stack((np.cos(angles), np.sin(angles)), axis=-1)
    return np.minimum(
        cast_circles(origin, direction, circles), cast_segments(origin, direction, segments)
    )


def circle_distances(points: Array, circles: Array) -> tuple[Array, Array]:
    """Signed surface distance (B, N) from points (B, 2) to circles, and the nearest points."""
    delta = points[:, None, :] - circles[None, :, :2]
    norm = np.sqrt(np.einsum("bnd,bnd->bn", delta, delta))
    unit = delta / np.maximum(norm, 1e-12)[..., None]
    return norm - circles[None, :, 2], circles[None, :, :2] + unit * circles[None, :, 2:3]


def segment_distances(points: Array, segments: Array) -> tuple[Array, Array]:
    """Distance (B, S) from points (B, 2) to segments, and the nearest points (B, S, 2)."""
    start = segments[None, :, :2]
    s = segments[None, :, 2:] - start
    length2 = np.maximum(np.einsum("bsd,bsd->bs", s, s), 1e-24)
    rel = points[:, None, :] - start
    u = np.clip(np.einsum("bsd,bsd->bs", rel, s) / length2, 0.0, 1.0)
    nearest = start + u[..., None] * s
    delta = points[:, None, :] - nearest
    return np.sqrt(np.einsum("bsd,bsd->bs", delta, delta)), nearest


def clearance(points: Array, circles: Array, segments: Array) -> Array:
    """Distance (B,) from each point to the nearest obstacle surface (negative inside a circle)."""
    best = np.full(len(points), np.inf)
    if len(circles):
        best = np.minimum(best, circle_distances(points, circles)[0].min(axis=1))
    if len(segments):
        best = np.minimum(best, segment_distances(points, segments)[0].min(axis=1))
    return best


def point_in_polygons(points: Array, polygons: list[Array]) -> Array:
    """Whether each point (B, 2) lies inside any of the polygons (even-odd rule): (B,) bool."""
    inside = np.zeros(len(points), dtype=bool)
    x, y = points[:, 0:1], points[:, 1:2]
    for poly in polygons:
        x1, y1 = poly[:, 0], poly[:, 1]
        x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
        crosses = (y1 > y) != (y2 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xs = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside |= (np.sum(crosses & (x < xs), axis=1) % 2) == 1
    return inside
