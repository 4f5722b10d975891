"""A uniform grid of cells over a world's segments and polygons, so that queries stay local.

Each cell lists the shapes whose bounding box, widened by a margin, touches it (compressed
rows: `starts` (C + 1,) into `entries`).  A ray walks the cells it crosses, nearest first, and
stops after the cell that holds its first hit; a distance query widens a ring of cells around
the point until the best distance found is no farther than the ring's edge.  Both return what
testing every segment returns, bit for bit: a shape's crossing or nearest point lies in a cell
that lists it, and the margin (far above rounding) covers points on the cells' borders.  Each
query runs over a whole batch of points in one call.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .geometry import nearest_offset, ray_segment
from .jit import kernel

Array = np.ndarray
MARGIN = 1e-6  # relative to the grid's span: widens each box on registration
MAX_SIDE = 256  # cells along the longer side at most
WIDER = 1 + 1e-9  # squared distances this close to the best may still be nearer by hypot


class Cells(NamedTuple):
    """A grid of nx * ny square cells of side `size` from (x0, y0), row j after row j - 1;
    cell j * nx + i lists entries[starts[cell]:starts[cell + 1]]."""

    x0: float
    y0: float
    size: float
    nx: int
    ny: int
    starts: Array
    entries: Array


def layout(boxes: Array) -> tuple[float, float, float, int, int, float]:
    """Grid origin, cell size, cells per side and registration margin for boxes (K, 4):
    about one box per cell over their extent, at most MAX_SIDE cells along the longer side."""
    if len(boxes) == 0:
        return 0.0, 0.0, 1.0, 0, 0, 0.0
    lo, hi = boxes[:, :2].min(axis=0), boxes[:, 2:].max(axis=0)
    span = float(max(hi - lo))
    margin = MARGIN * (1.0 + span + float(np.abs(boxes).max()))
    lo, hi = lo - 2 * margin, hi + 2 * margin
    width, height = hi - lo
    size = max(math.sqrt(width * height / len(boxes)), max(width, height) / MAX_SIDE)
    nx, ny = (max(1, math.ceil(side / size)) for side in (width, height))
    return float(lo[0]), float(lo[1]), size, nx, ny, margin


@kernel
def assign(
    boxes: Array, x0: float, y0: float, size: float, nx: int, ny: int, margin: float
) -> tuple[Array, Array]:
    """Compressed rows (starts, entries) listing, per cell, the boxes (K, 4) that touch it once
    widened by `margin`."""
    ranges = np.empty((boxes.shape[0], 4), np.int64)
    counts = np.zeros(nx * ny + 1, np.int64)
    for k in range(boxes.shape[0]):  # the columns i0..i1 and rows j0..j1 each box touches
        ranges[k, 0] = cell_of(boxes[k, 0] - margin, x0, size, nx)
        ranges[k, 1] = cell_of(boxes[k, 2] + margin, x0, size, nx)
        ranges[k, 2] = cell_of(boxes[k, 1] - margin, y0, size, ny)
        ranges[k, 3] = cell_of(boxes[k, 3] + margin, y0, size, ny)
        i0, i1, j0, j1 = ranges[k]
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                counts[j * nx + i + 1] += 1
    starts = np.cumsum(counts)
    fill = starts[:-1].copy()
    entries = np.empty(starts[-1], np.int64)
    for k in range(boxes.shape[0]):
        i0, i1, j0, j1 = ranges[k]
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                entries[fill[j * nx + i]] = k
                fill[j * nx + i] += 1
    return starts, entries


@kernel
def cell_of(p: float, origin: float, size: float, n: int) -> int:
    """The column (or row) of coordinate p, clamped to [0, n)."""
    return int(min(max(math.floor((p - origin) / size), 0.0), n - 1.0))


@kernel
def _slab(p: float, d: float, lo: float, hi: float, t0: float, t1: float) -> tuple[float, float]:
    """The part [t0, t1] of the ray p + t d that lies between lo and hi, along one axis."""
    if d == 0:
        return (t0, t1) if lo <= p <= hi else (1.0, 0.0)
    ta, tb = (lo - p) / d, (hi - p) / d
    return max(t0, min(ta, tb)), min(t1, max(ta, tb))


@kernel
def _borders(p: float, d: float, origin: float, size: float, i: int) -> tuple[float, float, int]:
    """Along one axis, for the ray p + t d from cell column (or row) i: the distance to the
    next border of cells, the distance between borders, and the step to the next cell."""
    if d == 0:
        return math.inf, math.inf, 0
    per = 1.0 / d
    if d > 0:
        return (origin + (i + 1) * size - p) * per, size * per, 1
    return (origin + i * size - p) * per, -size * per, -1


@kernel
def cast(
    origin: Array,
    cos: Array,
    sin: Array,
    reach: Array,
    segments: Array,
    cells: Cells,
    ranges: Array,
) -> None:
    """Lower `ranges` (B, K) to the distance along each ray (cos, sin: (B, K)) from `origin`
    (B, 2) to the first of `segments` it crosses, if that lies within `reach` (B,)."""
    x0, y0, size, nx, ny = cells.x0, cells.y0, cells.size, cells.nx, cells.ny
    starts, entries = cells.starts, cells.entries
    for b in range(origin.shape[0]):
        px, py = origin[b, 0], origin[b, 1]
        for k in range(cos.shape[1]):
            c, s = cos[b, k], sin[b, k]
            t0, t1 = _slab(px, c, x0, x0 + nx * size, 0.0, math.inf)  # the ray's part in the grid
            t0, t1 = _slab(py, s, y0, y0 + ny * size, t0, t1)
            best = math.inf
            i, j = cell_of(px + t0 * c, x0, size, nx), cell_of(py + t0 * s, y0, size, ny)
            tx, dtx, di = _borders(px, c, x0, size, i)
            ty, dty, dj = _borders(py, s, y0, size, j)
            while t0 <= t1 and 0 <= i < nx and 0 <= j < ny:
                for q in range(starts[j * nx + i], starts[j * nx + i + 1]):
                    e = entries[q]
                    x1, y1, x2, y2 = segments[e, 0], segments[e, 1], segments[e, 2], segments[e, 3]
                    best = min(best, ray_segment(px, py, c, s, x1, y1, x2, y2))
                if best <= min(tx, ty) or min(tx, ty) > reach[b]:  # further cells are further
                    break
                if tx < ty:
                    i, tx = i + di, tx + dtx
                else:
                    j, ty = j + dj, ty + dty
            if best <= reach[b]:
                ranges[b, k] = min(ranges[b, k], best)


@kernel
def nearest(points: Array, segments: Array, cells: Cells, distance: Array) -> None:
    """Lower `distance` (B,) to the distance from each of `points` (B, 2) to the nearest of
    `segments`."""
    x0, y0, size, nx, ny = cells.x0, cells.y0, cells.size, cells.nx, cells.ny
    starts, entries = cells.starts, cells.entries
    for b in range(points.shape[0]):
        px, py, best = points[b, 0], points[b, 1], distance[b]
        ci, cj = cell_of(px, x0, size, nx), cell_of(py, y0, size, ny)
        for k in range(max(nx, ny)):  # the ring of cells k steps from the point's cell
            for j in range(max(cj - k, 0), min(cj + k, ny - 1) + 1):
                edge = j == cj - k or j == cj + k  # a whole row of the ring, else its two ends
                i, last, step = (
                    (max(ci - k, 0), min(ci + k, nx - 1), 1) if edge else (ci - k, ci + k, 2 * k)
                )
                while i <= last:
                    if 0 <= i < nx:
                        for q in range(starts[j * nx + i], starts[j * nx + i + 1]):
                            e = entries[q]
                            x1, y1 = segments[e, 0], segments[e, 1]
                            x2, y2 = segments[e, 2], segments[e, 3]
                            dx, dy = nearest_offset(px, py, x1, y1, x2, y2)
                            if dx * dx + dy * dy <= best * best * WIDER:  # may be nearer
                                best = min(best, np.hypot(dx, dy))
                    i += step
            # what is not yet tested lies in cells beyond the inner borders of the block
            bound = math.inf
            if ci - k > 0:
                bound = min(bound, px - (x0 + (ci - k) * size))
            if ci + k < nx - 1:
                bound = min(bound, x0 + (ci + k + 1) * size - px)
            if cj - k > 0:
                bound = min(bound, py - (y0 + (cj - k) * size))
            if cj + k < ny - 1:
                bound = min(bound, y0 + (cj + k + 1) * size - py)
            if best <= bound:
                break
        distance[b] = best


@kernel
def cell_at(px: float, py: float, x0: float, y0: float, size: float, nx: int, ny: int) -> int:
    """The cell holding (px, py) in a grid (Cells' numbers), -1 outside it."""
    fx, fy = (px - x0) / size, (py - y0) / size
    if 0 <= fx < nx and 0 <= fy < ny:
        return int(fy) * nx + int(fx)
    return -1
