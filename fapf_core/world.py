"""A scenario compiled for fast queries: static circles and segments, moving circles, the goal.

The queries run as compiled kernels (world_kernels.py) over the world packed once into two
flat arrays (`World.packed`), so that a kernel call pays two arguments for the whole world.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import world_kernels as kernels
from .geometry import polygon_edges
from .motion import Path, random_walk_path, waypoint_path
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
        self.packed = kernels.pack(self)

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
        first = len(segments)
        for poly in polygons:
            groups.append(list(range(first, first + len(poly))))
            first += len(poly)
        walls = np.asarray(segments, float).reshape(-1, 4)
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
            segments=np.vstack((walls, polygon_edges(polygons))),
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
        return kernels.circles_at_time(*self.packed, float(t))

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
        rays = cos.shape
        if (
            origin.shape[1:] != (2,)
            or len(rays) != 2
            or sin.shape != rays
            or rays[0] != len(origin)
        ):
            raise ValueError(
                "World.scan: need origin (B, 2) and cos, sin (B, K); got "
                f"{origin.shape}, {cos.shape}, {sin.shape}"
            )
        limit = np.full(len(origin), max_range, dtype=float)
        ranges, clearance = np.empty(cos.shape), np.empty(len(origin))
        kernels.scan_world(*self.packed, float(t), origin, cos, sin, limit, ranges, clearance)
        return ranges, clearance

    def nearest_obstacles(self, points: Array, t: float) -> tuple[Array, Array]:
        """Per obstacle (circles, moving circles, then each wall and polygon), the distance
        (B, G) and the nearest point (B, G, 2) from each point (B, 2)."""
        points = np.ascontiguousarray(points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2:
            raise ValueError(f"World.nearest_obstacles: need points (B, 2), got {points.shape}")
        count = len(self.circles) + len(self.movers) + len(self.segment_groups)
        dist, near = np.empty((len(points), count)), np.empty((len(points), count, 2))
        kernels.nearest_obstacles(*self.packed, points, float(t), dist, near)
        return dist, near
