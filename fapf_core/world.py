"""A scenario compiled for fast queries: static circles and segments, moving circles, the goal.

The world is packed once into two flat arrays, reals and an int64 index (`World.packed`), that
every compiled query takes and reads back with `unpack`: a kernel call pays two arguments for
the whole world.  Segments and polygons are listed in a grid of cells (fapf_core.cells), so
that a robot among hundreds of grid cells tests the few near it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from . import cells as cellgrid
from .cells import Cells
from .geometry import inside_polygon, nearest_on_segment, polygon_edges, ray_circle
from .jit import kernel
from .motion import Path, interp, random_walk_path, waypoint_path
from .scenario import Motion, Scenario, grid_boxes, wall_polygon

Array = np.ndarray


def _path(motion: Motion, start: Array, bounds: Array, horizon: float) -> Path:
    if motion.kind == "waypoints":
        return waypoint_path(np.asarray(motion.waypoints), motion.speed, motion.mode, horizon)
    box = np.asarray(motion.box if motion.box is not None else bounds, dtype=float)
    return random_walk_path(start, motion.speed, motion.turn_std, box, motion.seed, horizon)


@dataclass
class World:
    """Everything a robot can bump into, and where the goal is, at any time t."""

    bounds: Array  # (4,) xmin, ymin, xmax, ymax
    circles: Array  # (N, 3) static
    segments: Array  # (S, 4) static
    polygons: list[Array]  # closed shapes, for inside tests
    # (G, L) segment indices of each zero-thickness wall, then of each polygon in order (its
    # edges, consecutive), -1 padded
    segment_groups: Array
    movers: list[tuple[float, Path]] = field(default_factory=list)
    goal_path: Path | None = None
    goal_fixed: Array = field(default_factory=lambda: np.zeros(2))
    packed: tuple[Array, Array] = field(init=False, repr=False)  # what the kernels read

    def __post_init__(self) -> None:
        self.packed = pack(self)

    @classmethod
    def from_scenario(cls, sc: Scenario) -> World:
        polygons = [np.asarray(p.vertices, float) for p in sc.polygons]
        segments: list[list[float]] = []
        groups: list[list[int]] = []
        for wall in sc.walls:
            rect = wall_polygon(wall)
            if rect is None:
                groups.append([len(segments)])
                segments.append([*wall.start, *wall.end])
            else:
                polygons.append(rect)
        if sc.grid is not None:
            polygons.extend(grid_boxes(sc.grid))
        for poly in polygons:
            groups.append(list(range(len(segments), len(segments) + len(poly))))
            segments.extend(polygon_edges(poly).tolist())
        width = max((len(g) for g in groups), default=0)
        padded = np.full((len(groups), width), -1, dtype=int)
        for i, g in enumerate(groups):
            padded[i, : len(g)] = g
        bounds = np.asarray(sc.bounds, float)
        horizon = sc.time_limit + 1.0
        movers = [
            (
                m.radius,
                _path(m.motion, np.asarray(m.start or m.motion.waypoints[0]), bounds, horizon),
            )
            for m in sc.moving
        ]
        goal = np.asarray(sc.goal.position, float)
        goal_path = None if sc.goal.motion is None else _path(sc.goal.motion, goal, bounds, horizon)
        return cls(
            bounds=bounds,
            circles=np.asarray([[*c.center, c.radius] for c in sc.circles], float).reshape(-1, 3),
            segments=np.asarray(segments, float).reshape(-1, 4),
            polygons=polygons,
            segment_groups=padded,
            movers=movers,
            goal_path=goal_path,
            goal_fixed=goal,
        )

    def static_only(self) -> World:
        """The same world without its moving obstacles (for drawing them separately)."""
        return replace(self, movers=[])

    def circles_at(self, t: float) -> Array:
        """Static and moving circles at time t, (N + M, 3)."""
        return _circles_at_time(*self.packed, float(t))

    def goal_at(self, t: float) -> Array:
        """Goal position (2,) at time t."""
        return self.goal_fixed if self.goal_path is None else self.goal_path.position(t)

    def scan(
        self, origin: Array, cos: Array, sin: Array, t: float, max_range: Array | float = np.inf
    ) -> tuple[Array, Array]:
        """Ranges (B, K) along rays (cos, sin) from origins (B, 2) and the origins' clearance
        (B,), negative inside an obstacle.  Circles whose surface lies beyond max_range ((B,)
        or scalar) are not cast (their rays may read inf)."""
        origin, cos, sin = (np.ascontiguousarray(a, dtype=float) for a in (origin, cos, sin))
        limit = np.broadcast_to(np.asarray(max_range, dtype=float), (len(origin),))
        ranges, clearance = np.empty(cos.shape), np.empty(len(origin))
        _scan(
            *self.packed, origin, cos, sin, float(t), np.ascontiguousarray(limit), ranges, clearance
        )
        return ranges, clearance

    def nearest_obstacles(self, points: Array, t: float) -> tuple[Array, Array]:
        """Per obstacle (circles, moving circles, then each wall and polygon), the distance
        (B, G) and the nearest point (B, G, 2) from each point (B, 2)."""
        points = np.ascontiguousarray(points, dtype=float)
        count = len(self.circles) + len(self.movers) + len(self.segment_groups)
        dist, near = np.empty((len(points), count)), np.empty((len(points), count, 2))
        _nearest_obstacles(*self.packed, points, float(t), dist, near)
        return dist, near


class Packed(NamedTuple):
    """The world as kernels read it (unpack gives it from World.packed)."""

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


HEADER = 11  # index[:HEADER]: the sizes unpack reads the regions by


def pack(world: World) -> tuple[Array, Array]:
    """The reals and the int64 index of `world` (regions in Packed's order, sizes first)."""
    paths = [path for _, path in world.movers]
    if world.goal_path is not None:
        paths.append(world.goal_path)
    tracks = [np.column_stack((p.times, p.points)) for p in paths]
    groups = world.segment_groups
    group_rows = np.column_stack((groups[:, :1], (groups >= 0).sum(axis=1)))
    boxes = np.array([[*p.min(axis=0), *p.max(axis=0)] for p in world.polygons]).reshape(-1, 4)
    seg = world.segments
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


@kernel
def unpack(values: Array, index: Array) -> Packed:
    """The Packed view of a world's two arrays (no copies)."""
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
def _circles_at_time(values: Array, index: Array, t: float) -> Array:
    return circles_at(unpack(values, index), t)


@kernel
def goal_position(w: Packed, t: float) -> tuple[float, float]:
    """Goal position at time t."""
    if w.track_starts.shape[0] - 1 > w.radii.shape[0]:
        return _track(w, w.radii.shape[0], t)
    return w.goal[0], w.goal[1]


@kernel
def _inside(w: Packed, px: float, py: float) -> bool:
    """Whether (px, py) lies inside any of the world's polygons."""
    first_polygon = w.groups.shape[0] - w.polygons
    for p in cellgrid.listed(px, py, w.polygon_cells):
        box = w.boxes[p]
        if box[0] <= px <= box[2] and box[1] <= py <= box[3]:
            first, count = w.groups[first_polygon + p, 0], w.groups[first_polygon + p, 1]
            if inside_polygon(px, py, w.segments[first : first + count]):
                return True
    return False


@kernel
def scan_point(
    w: Packed,
    circles: Array,
    px: float,
    py: float,
    cos: Array,
    sin: Array,
    max_range: float,
    ranges: Array,
) -> float:
    """Fill `ranges` (K,) along rays (cos, sin) from (px, py) and return its clearance, given
    the circles at this time (World.scan for one point)."""
    ranges[:] = math.inf
    clear = math.inf
    for n in range(circles.shape[0]):
        dx, dy, r = circles[n, 0] - px, circles[n, 1] - py, circles[n, 2]
        gap = math.sqrt(dx * dx + dy * dy) - r
        clear = min(clear, gap)
        if gap <= max_range:
            for k in range(ranges.shape[0]):
                ranges[k] = min(ranges[k], ray_circle(dx, dy, cos[k], sin[k], r))
    for k in range(ranges.shape[0]):
        ranges[k] = min(
            ranges[k], cellgrid.cast(px, py, cos[k], sin[k], w.segments, w.segment_cells)
        )
    clear = cellgrid.nearest(px, py, w.segments, w.segment_cells, clear)
    return -abs(clear) if w.polygons and _inside(w, px, py) else clear


@kernel
def _scan(
    values: Array,
    index: Array,
    origin: Array,
    cos: Array,
    sin: Array,
    t: float,
    max_range: Array,
    ranges: Array,
    clearance: Array,
) -> None:
    w = unpack(values, index)
    circles = circles_at(w, t)
    for b in range(origin.shape[0]):
        clearance[b] = scan_point(
            w, circles, origin[b, 0], origin[b, 1], cos[b], sin[b], max_range[b], ranges[b]
        )


@kernel
def _nearest_obstacles(
    values: Array, index: Array, points: Array, t: float, dist: Array, near: Array
) -> None:
    w = unpack(values, index)
    circles = circles_at(w, t)
    n = circles.shape[0]
    for b in range(points.shape[0]):
        px, py = points[b, 0], points[b, 1]
        for c in range(n):
            dx, dy, r = px - circles[c, 0], py - circles[c, 1], circles[c, 2]
            norm = math.hypot(dx, dy)
            scale = max(norm, 1e-12)
            dist[b, c] = norm - r
            near[b, c, 0], near[b, c, 1] = (
                circles[c, 0] + dx / scale * r,
                circles[c, 1] + dy / scale * r,
            )
        for g in range(w.groups.shape[0]):
            first, count = w.groups[g, 0], w.groups[g, 1]
            best, bx, by = nearest_on_segment(px, py, w.segments[first])
            for e in range(first + 1, first + count):
                d, x, y = nearest_on_segment(px, py, w.segments[e])
                if d < best:
                    best, bx, by = d, x, y
            dist[b, n + g], near[b, n + g, 0], near[b, n + g, 1] = best, bx, by
