"""A uniform grid of cells over a world's segments and polygons, so that queries stay local.

Each cell lists the shapes whose bounding box, widened by a margin, touches it (compressed
rows: `starts` (C + 1,) into `entries`).  A ray walks the cells it crosses, nearest first, and
stops after the cell that holds its first hit; a distance query widens a ring of cells around
the point until the best distance found is no farther than the ring's edge.  Both return what
testing every segment returns, bit for bit: a shape's crossing or nearest point lies in a cell
that lists it, and the margin (far above rounding) covers points on the cells' borders.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .geometry import nearest_on_segment, ray_segment
from .jit import kernel

Array = np.ndarray
MARGIN = 1e-6  # relative to the grid's span: widens each box on registration
MAX_SIDE = 256  # cells along the longer side at most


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
    for k in range(boxes.shape[0]):
        i0, i1 = (
            cell_of(boxes[k, 0] - margin, x0, size, nx),
            cell_of(boxes[k, 2] + margin, x0, size, nx),
        )
        j0, j1 = (
            cell_of(boxes[k, 1] - margin, y0, size, ny),
            cell_of(boxes[k, 3] + margin, y0, size, ny),
        )
        ranges[k] = i0, i1, j0, j1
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
def _exit(p: float, d: float, origin: float, size: float, i: int) -> float:
    """Distance along the ray p + t d to the far border of cell column (or row) i."""
    if d > 0:
        return (origin + (i + 1) * size - p) / d
    if d < 0:
        return (origin + i * size - p) / d
    return math.inf


@kernel
def cast(px: float, py: float, c: float, s: float, segments: Array, cells: Cells) -> float:
    """Distance along the ray (c, s) from (px, py) to the first of `segments` it crosses."""
    x0, y0, size, nx, ny = cells.x0, cells.y0, cells.size, cells.nx, cells.ny
    best = math.inf
    if nx == 0:
        return best
    t0, t1 = _slab(px, c, x0, x0 + nx * size, 0.0, math.inf)
    t0, t1 = _slab(py, s, y0, y0 + ny * size, t0, t1)
    if t0 > t1:
        return best
    i, j = cell_of(px + t0 * c, x0, size, nx), cell_of(py + t0 * s, y0, size, ny)
    while 0 <= i < nx and 0 <= j < ny:
        cell = j * nx + i
        for k in range(cells.starts[cell], cells.starts[cell + 1]):
            best = min(best, ray_segment(px, py, c, s, segments[cells.entries[k]]))
        tx, ty = _exit(px, c, x0, size, i), _exit(py, s, y0, size, j)
        if best <= min(tx, ty):  # what lies in cells further on is further away
            return best
        if tx < ty:
            i += 1 if c > 0 else -1
        else:
            j += 1 if s > 0 else -1
    return best


@kernel
def _nearest_in(
    px: float, py: float, segments: Array, cells: Cells, cell: int, best: float
) -> float:
    for k in range(cells.starts[cell], cells.starts[cell + 1]):
        best = min(best, nearest_on_segment(px, py, segments[cells.entries[k]])[0])
    return best


@kernel
def nearest(px: float, py: float, segments: Array, cells: Cells, best: float) -> float:
    """The smaller of `best` and the distance from (px, py) to the nearest of `segments`."""
    x0, y0, size, nx, ny = cells.x0, cells.y0, cells.size, cells.nx, cells.ny
    if nx == 0:
        return best
    ci, cj = cell_of(px, x0, size, nx), cell_of(py, y0, size, ny)
    for k in range(max(nx, ny)):  # the ring of cells k steps from the point's cell
        i_lo, i_hi, j_lo, j_hi = (
            max(ci - k, 0),
            min(ci + k, nx - 1),
            max(cj - k, 0),
            min(cj + k, ny - 1),
        )
        for j in range(j_lo, j_hi + 1):
            if j == cj - k or j == cj + k:
                for i in range(i_lo, i_hi + 1):
                    best = _nearest_in(px, py, segments, cells, j * nx + i, best)
            else:
                if ci - k >= 0:
                    best = _nearest_in(px, py, segments, cells, j * nx + ci - k, best)
                if ci + k < nx:
                    best = _nearest_in(px, py, segments, cells, j * nx + ci + k, best)
        # anything not yet tested lies in cells beyond the block's inner borders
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
            return best
    return best


@kernel
def listed(px: float, py: float, cells: Cells) -> Array:
    """The entries of the cell holding (px, py), none when it lies outside the grid."""
    fx, fy = (px - cells.x0) / cells.size, (py - cells.y0) / cells.size
    if cells.nx == 0 or not (0 <= fx < cells.nx and 0 <= fy < cells.ny):
        return cells.entries[:0]
    cell = int(fy) * cells.nx + int(fx)
    return cells.entries[cells.starts[cell] : cells.starts[cell + 1]]
