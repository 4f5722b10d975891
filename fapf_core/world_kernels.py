"""The world's queries as compiled kernels, over its packed form.

`pack` lays a World out in two flat arrays, reals and an int64 index whose first HEADER
entries are the sizes of the regions that follow; `unpack` reads them back as a Packed view
inside a kernel (no copies).  Segments and polygons are listed in a grid of cells
(fapf_core.cells), so that a robot among hundreds of grid cells tests the few near it.  Each
query runs over a whole batch of points: kernels pay for passing arrays per call, not per
point.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from . import cells as cellgrid
from .cells import Cells
from .geometry import crosses, nearest_point, ray_circle
from .jit import kernel
from .motion import interp

if TYPE_CHECKING:
    from .world import World

Array = np.ndarray


class Packed(NamedTuple):
    """The world as kernels read it."""

    circles: Array  # (N, 3) static
    segments: Array  # (S, 4)
    groups: Array  # (G, 2) first segment and count of each wall or polygon
    polygons: int  # the last `polygons` groups are the closed polygons
    boxes: Array  # (P, 4) their bounding boxes
    radii: Array  # (M,) of the moving circles
    tracks: Array  # (T, 3) time, x, y: the movers' paths, then the goal's when it moves
    track_starts: Array  # (paths + 1,) first row of each path
    goal: Array  # (2,) the goal when it does not move
    segment_cells: Cells
    polygon_cells: Cells


HEADER = 11  # sizes: circles, segments, groups, polygons, movers, paths, track rows, nx, ny,
# segment entries, polygon entries


def pack(world: World) -> tuple[Array, Array]:
    """The reals and the int64 index of `world`, regions in Packed's order."""
    paths = [path for _, path in world.movers]
    if world.goal_path is not None:
        paths.append(world.goal_path)
    tracks = [np.column_stack((p.times, p.points)) for p in paths]
    groups = world.segment_groups
    group_rows = np.column_stack((groups[:, :1], (groups >= 0).sum(axis=1)))  # first, count
    seg = world.segments
    boxes = _polygon_boxes(seg, group_rows[len(groups) - len(world.polygons) :, 0])
    seg_boxes = np.hstack((np.minimum(seg[:, :2], seg[:, 2:]), np.maximum(seg[:, :2], seg[:, 2:])))
    grid = cellgrid.layout(seg_boxes)  # the polygons are listed on the segments' grid
    seg_starts, seg_entries = cellgrid.assign(seg_boxes, *grid)
    poly_starts, poly_entries = cellgrid.assign(boxes, *grid)
    x0, y0, size, nx, ny, _ = grid
    sizes = [len(world.circles), len(seg), len(groups), len(world.polygons), len(world.movers)]
    sizes += [len(paths), sum(len(t) for t in tracks), nx, ny, len(seg_entries), len(poly_entries)]
    reals = [world.circles, seg, boxes, [r for r, _ in world.movers], *tracks]
    reals += [world.goal_fixed, [x0, y0, size]]
    starts = np.cumsum([0] + [len(t) for t in tracks])
    ints = [sizes, group_rows, starts, seg_starts, seg_entries, poly_starts, poly_entries]
    return (
        np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in reals]),
        np.concatenate([np.ravel(np.asarray(a, dtype=np.int64)) for a in ints]),
    )


def _polygon_boxes(segments: Array, firsts: Array) -> Array:
    """Bounding boxes (P, 4) of the polygons whose edges run from `firsts` (P,), one polygon
    after the other to the last segment: the boxes of the edges' start points (the vertices)."""
    if len(firsts) == 0:
        return np.zeros((0, 4))
    starts = segments[:, :2]
    return np.hstack((np.minimum.reduceat(starts, firsts), np.maximum.reduceat(starts, firsts)))


@kernel
def unpack(values: Array, index: Array) -> Packed:
    """The Packed view of a world's two arrays."""
    n, s, g, p, m = index[0], index[1], index[2], index[3], index[4]
    paths, rows, nx, ny = index[5], index[6], index[7], index[8]
    n_seg, n_poly = index[9], index[10]
    v, i = 0, HEADER
    circles = values[v : v + 3 * n].reshape((n, 3))
    v += 3 * n
    segments = values[v : v + 4 * s].reshape((s, 4))
    v += 4 * s
    boxes = values[v : v + 4 * p].reshape((p, 4))
    v += 4 * p
    radii = values[v : v + m]
    v += m
    tracks = values[v : v + 3 * rows].reshape((rows, 3))
    v += 3 * rows
    goal = values[v : v + 2]
    x0, y0, size = values[v + 2], values[v + 3], values[v + 4]
    groups = index[i : i + 2 * g].reshape((g, 2))
    i += 2 * g
    track_starts = index[i : i + paths + 1]
    i += paths + 1
    seg_starts = index[i : i + nx * ny + 1]
    i += nx * ny + 1
    seg_entries = index[i : i + n_seg]
    i += n_seg
    poly_starts = index[i : i + nx * ny + 1]
    i += nx * ny + 1
    poly_entries = index[i : i + n_poly]
    return Packed(
        circles,
        segments,
        groups,
        p,
        boxes,
        radii,
        tracks,
        track_starts,
        goal,
        Cells(x0, y0, size, nx, ny, seg_starts, seg_entries),
        Cells(x0, y0, size, nx, ny, poly_starts, poly_entries),
    )


@kernel
def _track(w: Packed, path: int, t: float) -> tuple[float, float]:
    """Position at time t on path `path` of the world."""
    rows = w.tracks[w.track_starts[path] : w.track_starts[path + 1]]
    return interp(t, rows[:, 0], rows[:, 1]), interp(t, rows[:, 0], rows[:, 2])


@kernel
def circles_at(w: Packed, t: float) -> Array:
    """Static and moving circles at time t, (N + M, 3)."""
    n, m = w.circles.shape[0], w.radii.shape[0]
    out = np.empty((n + m, 3))
    out[:n] = w.circles
    for k in range(m):
        out[n + k, 0], out[n + k, 1] = _track(w, k, t)
        out[n + k, 2] = w.radii[k]
    return out


@kernel
def goal_position(w: Packed, t: float) -> tuple[float, float]:
    """Goal position at time t."""
    if w.track_starts.shape[0] - 1 > w.radii.shape[0]:
        return _track(w, w.radii.shape[0], t)
    return w.goal[0], w.goal[1]


@kernel
def _cast_circles(
    circles: Array,
    origin: Array,
    cos: Array,
    sin: Array,
    max_range: Array,
    ranges: Array,
    clearance: Array,
) -> None:
    """Ranges (B, K) to the circles whose surface lies within max_range (B,), the others read
    inf; the clearance (B,) to the nearest circle."""
    for b in range(origin.shape[0]):
        clear = math.inf
        ranges[b] = math.inf
        for n in range(circles.shape[0]):
            dx, dy, r = circles[n, 0] - origin[b, 0], circles[n, 1] - origin[b, 1], circles[n, 2]
            gap = math.sqrt(dx * dx + dy * dy) - r
            clear = min(clear, gap)
            if gap <= max_range[b]:
                for k in range(ranges.shape[1]):
                    ranges[b, k] = min(ranges[b, k], ray_circle(dx, dy, cos[b, k], sin[b, k], r))
        clearance[b] = clear


@kernel
def _negative_inside(w: Packed, points: Array, clearance: Array) -> None:
    """Make the clearance (B,) of points inside a polygon negative."""
    cells, seg, first_polygon = w.polygon_cells, w.segments, w.groups.shape[0] - w.polygons
    for b in range(points.shape[0]):
        px, py = points[b, 0], points[b, 1]
        cell = cellgrid.cell_at(px, py, cells.x0, cells.y0, cells.size, cells.nx, cells.ny)
        if cell < 0:
            continue
        for q in range(cells.starts[cell], cells.starts[cell + 1]):
            p = cells.entries[q]
            if not (w.boxes[p, 0] <= px <= w.boxes[p, 2] and w.boxes[p, 1] <= py <= w.boxes[p, 3]):
                continue
            first, count = w.groups[first_polygon + p, 0], w.groups[first_polygon + p, 1]
            odd = False
            for e in range(first, first + count):
                odd ^= crosses(px, py, seg[e, 0], seg[e, 1], seg[e, 2], seg[e, 3])
            if odd:
                clearance[b] = -abs(clearance[b])
                break


@kernel
def scan(
    w: Packed,
    t: float,
    origin: Array,
    cos: Array,
    sin: Array,
    max_range: Array,
    reach: Array,
    ranges: Array,
    clearance: Array,
) -> None:
    """Fill ranges (B, K) along rays (cos, sin) from origins (B, 2) and the origins' clearance
    (B,), negative inside an obstacle, at time t (World.scan).  Circles whose surface lies
    beyond max_range (B,) are not cast, nor segments crossed beyond reach (B,): they read inf."""
    _cast_circles(circles_at(w, t), origin, cos, sin, max_range, ranges, clearance)
    if w.segments.shape[0]:
        cellgrid.cast(origin, cos, sin, reach, w.segments, w.segment_cells, ranges)
        cellgrid.nearest(origin, w.segments, w.segment_cells, clearance)
    if w.polygons:
        _negative_inside(w, origin, clearance)


@kernel
def scan_world(
    values: Array,
    index: Array,
    t: float,
    origin: Array,
    cos: Array,
    sin: Array,
    max_range: Array,
    ranges: Array,
    clearance: Array,
) -> None:
    """scan() of a world given as World.packed, every segment crossed counted."""
    reach = np.full(origin.shape[0], math.inf)
    scan(unpack(values, index), t, origin, cos, sin, max_range, reach, ranges, clearance)


@kernel
def circles_at_time(values: Array, index: Array, t: float) -> Array:
    """circles_at() of a world given as World.packed."""
    return circles_at(unpack(values, index), t)


@kernel
def nearest_obstacles(
    values: Array, index: Array, points: Array, t: float, dist: Array, near: Array
) -> None:
    """Per obstacle, the distance (B, G) and nearest point (B, G, 2) from points (B, 2)."""
    w = unpack(values, index)
    circles, seg = circles_at(w, t), w.segments
    n = circles.shape[0]
    for b in range(points.shape[0]):
        px, py = points[b, 0], points[b, 1]
        for c in range(n):
            dx, dy, r = px - circles[c, 0], py - circles[c, 1], circles[c, 2]
            norm = np.hypot(dx, dy)
            scale = max(norm, 1e-12)
            dist[b, c] = norm - r
            near[b, c, 0] = circles[c, 0] + dx / scale * r
            near[b, c, 1] = circles[c, 1] + dy / scale * r
        for g in range(w.groups.shape[0]):
            best, bx, by = math.inf, 0.0, 0.0
            for e in range(w.groups[g, 0], w.groups[g, 0] + w.groups[g, 1]):
                x, y = nearest_point(px, py, seg[e, 0], seg[e, 1], seg[e, 2], seg[e, 3])
                dx, dy = px - x, py - y
                if dx * dx + dy * dy > best * best * cellgrid.WIDER:  # farther, even by hypot
                    continue
                d = np.hypot(dx, dy)
                if d < best or e == w.groups[g, 0]:  # the first nearest, as argmin
                    best, bx, by = d, x, y
            dist[b, n + g], near[b, n + g, 0], near[b, n + g, 1] = best, bx, by
