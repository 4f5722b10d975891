"""A scenario compiled for fast queries: static circles and segments, moving circles, the goal."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import geometry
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
    segment_groups: Array  # (G, L) segment indices of each polygon/wall, -1 padded
    movers: list[tuple[float, Path]] = field(default_factory=list)
    goal_path: Path | None = None
    goal_fixed: Array = field(default_factory=lambda: np.zeros(2))
    inside: geometry.PolygonSet = field(init=False, repr=False)  # the polygons, for inside tests

    def __post_init__(self) -> None:
        self.inside = geometry.PolygonSet.of(self.polygons)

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
            segments.extend(geometry.polygon_edges(poly).tolist())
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
        if not self.movers:
            return self.circles
        moving = np.array([[*path.position(t), r] for r, path in self.movers])
        return np.vstack((self.circles, moving))

    def goal_at(self, t: float) -> Array:
        """Goal position (2,) at time t."""
        return self.goal_fixed if self.goal_path is None else self.goal_path.position(t)

    def clearance(self, points: Array, t: float) -> Array:
        """Signed distance (B,) from points to the nearest obstacle surface (< 0 inside)."""
        d = geometry.clearance(points, self.circles_at(t), self.segments)
        return self._inside_negative(points, d)

    def scan(
        self, origin: Array, cos: Array, sin: Array, t: float, max_range: Array | float = np.inf
    ) -> tuple[Array, Array]:
        """Ranges (B, K) along rays (cos, sin) and the clearance (B,) of the origins, in one
        pass (ranges past max_range may read inf)."""
        circles = self.circles_at(t)
        ranges, d = geometry.scan(origin, cos, sin, circles, self.segments, max_range)
        return ranges, self._inside_negative(origin, d)

    def _inside_negative(self, points: Array, d: Array) -> Array:
        """Make the clearance of points inside a polygon negative."""
        if self.polygons:
            d = np.where(self.inside.contains(points), -np.abs(d), d)
        return d

    def nearest_obstacles(self, points: Array, t: float) -> tuple[Array, Array]:
        """Per obstacle, the distance (B, G) and nearest point (B, G, 2) from each point."""
        dist, near = geometry.circle_distances(points, self.circles_at(t))
        if len(self.segment_groups):
            sd, sn = geometry.segment_distances(points, self.segments)
            idx = self.segment_groups
            gd = np.where(idx >= 0, sd[:, np.maximum(idx, 0)], np.inf)  # (B, G, L)
            pick = idx[np.arange(len(idx))[None, :], gd.argmin(axis=2)]  # (B, G)
            rows = np.arange(len(points))[:, None]
            dist = np.hstack((dist, sd[rows, pick]))
            near = np.concatenate((near, sn[rows, pick]), axis=1)
        return dist, near
