"""Scenario files: TOML data validated with pydantic, compiled into a World of circles/segments."""

from __future__ import annotations

from importlib import resources
from pathlib import Path as FilePath
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from .errors import ConfigError, did_you_mean
from .limits import MAX_GRID_CELLS
from .tomlio import DataModel, Integer, Number, invalid, read_toml

Point = tuple[Number, Number]
Positive = Annotated[Number, Field(gt=0)]
GRID_CELLS = "#."  # occupied, free


class Motion(DataModel):
    """How a moving obstacle or goal moves: along waypoints, or a seeded random walk."""

    kind: Literal["waypoints", "random_walk"]
    speed: Annotated[Number, Field(ge=0)] = Field(description="m/s")
    waypoints: list[Point] = Field(default_factory=list)
    mode: Literal["once", "loop", "bounce"] = "bounce"
    turn_std: Annotated[Number, Field(ge=0)] = Field(0.5, description="rad/sqrt(s), random walk")
    box: tuple[Number, Number, Number, Number] | None = Field(
        None, description="random walk limits"
    )
    seed: Integer = 0

    @model_validator(mode="after")
    def _enough_waypoints(self) -> Motion:
        if self.kind == "waypoints" and len(self.waypoints) < 2:
            raise ValueError("a waypoints motion needs at least 2 waypoints")
        if self.box is not None and not (self.box[0] < self.box[2] and self.box[1] < self.box[3]):
            raise ValueError("box must be [xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax")
        return self


class Circle(DataModel):
    center: Point
    radius: Positive


class Polygon(DataModel):
    vertices: list[Point] = Field(min_length=3)

    @model_validator(mode="after")
    def _simple(self) -> Polygon:
        v = np.asarray(self.vertices, float)
        crossing = _self_intersection(v)
        if crossing is not None:
            raise ValueError(f"edges {crossing[0]} and {crossing[1]} cross: not a simple polygon")
        if abs(_signed_area(v)) <= 1e-12:
            raise ValueError("vertices enclose no area (collinear or repeated points)")
        return self


class Wall(DataModel):
    start: Point
    end: Point
    thickness: Annotated[Number, Field(ge=0)] = 0.0

    @model_validator(mode="after")
    def _has_length(self) -> Wall:
        if self.start == self.end:
            raise ValueError("start and end are the same point: a wall needs a length")
        return self


class Grid(DataModel):
    """Occupancy grid: rows of text, '#' occupied, top row first; cell (0, 0) at `origin`."""

    origin: Point = (0.0, 0.0)
    resolution: Positive
    rows: list[str] = Field(min_length=1)

    @model_validator(mode="after")
    def _rectangular(self) -> Grid:
        width = len(self.rows[0])
        if width * len(self.rows) > MAX_GRID_CELLS:
            raise ValueError(
                f"{len(self.rows)} x {width} cells; at most {MAX_GRID_CELLS:,} (512 x 512)"
            )
        for r, row in enumerate(self.rows):
            if len(row) != width:
                raise ValueError(f"row {r} has {len(row)} cells, row 0 has {width}: rows differ")
            unknown = set(row) - set(GRID_CELLS)
            if unknown:
                raise ValueError(
                    f"row {r} has {sorted(unknown)[0]!r}: cells are '#' (occupied) or '.' (free)"
                )
        return self

    def occupied(self, point: Point) -> bool:
        """Whether the point lies in an occupied cell."""
        c = int(np.floor((point[0] - self.origin[0]) / self.resolution))
        r = len(self.rows) - 1 - int(np.floor((point[1] - self.origin[1]) / self.resolution))
        return 0 <= r < len(self.rows) and 0 <= c < len(self.rows[r]) and self.rows[r][c] == "#"


class Moving(DataModel):
    radius: Positive
    start: Point | None = None
    motion: Motion


class Start(DataModel):
    pose: tuple[Number, Number, Number]


class Goal(DataModel):
    position: Point
    tolerance: Positive = 0.15
    motion: Motion | None = None


class Scenario(DataModel):
    """One navigation task: world, obstacles, start, goal, limits."""

    name: str
    description: str = ""
    provenance: str = Field("", description="where the layout comes from (paper or ours)")
    bounds: tuple[Number, Number, Number, Number]
    time_limit: Positive = 120.0
    start: Start
    goal: Goal
    circles: list[Circle] = Field(default_factory=list)
    polygons: list[Polygon] = Field(default_factory=list)
    walls: list[Wall] = Field(default_factory=list)
    grid: Grid | None = None
    moving: list[Moving] = Field(default_factory=list)

    @model_validator(mode="after")
    def _bounds_ordered(self) -> Scenario:
        x0, y0, x1, y1 = self.bounds
        if not (x0 < x1 and y0 < y1):
            raise ValueError(
                "bounds must be [xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax"
            )
        for what, (x, y) in (("start.pose", self.start.pose[:2]), ("goal", self.goal.position)):
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                raise ValueError(f"{what} ({x:g}, {y:g}) lies outside the bounds {self.bounds}")
        inside = _obstacle_at(self, self.goal.position)
        if inside:
            raise ValueError(
                f"goal {self.goal.position} lies inside {inside}: it cannot be reached"
            )
        return self


def _obstacle_at(sc: Scenario, point: Point) -> str:
    """The static obstacle (as a key path) that contains the point, or ''."""
    p = np.asarray(point, float)
    for i, c in enumerate(sc.circles):
        if np.hypot(*(p - c.center)) < c.radius:
            return f"circles[{i}]"
    shapes: list[tuple[str, np.ndarray | None]] = [
        (f"polygons[{i}]", np.asarray(q.vertices, float)) for i, q in enumerate(sc.polygons)
    ]
    shapes += [(f"walls[{i}]", wall_polygon(w)) for i, w in enumerate(sc.walls)]
    for name, shape in shapes:
        if shape is not None and _contains(shape, p):
            return name
    if sc.grid is not None and sc.grid.occupied(point):
        return "an occupied grid cell"
    return ""


def _contains(v: np.ndarray, p: np.ndarray) -> bool:
    """Whether point p lies inside the closed polygon (V, 2) (even-odd rule)."""
    (x1, y1), (x2, y2) = v.T, np.roll(v, -1, axis=0).T
    crosses = (y1 > p[1]) != (y2 > p[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = x1 + (p[1] - y1) * (x2 - x1) / (y2 - y1)
    return bool(np.count_nonzero(crosses & (p[0] < xs)) % 2)


def _signed_area(v: np.ndarray) -> float:
    """Shoelace area of a closed polygon (V, 2), positive counter-clockwise."""
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _self_intersection(v: np.ndarray) -> tuple[int, int] | None:
    """Two non-adjacent edges of a closed polygon (V, 2) that touch or cross, or None."""
    n = len(v)
    a, b = v, np.roll(v, -1, axis=0)
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue  # the closing edge meets the first at vertex 0
            if _segments_meet(a[i], b[i], a[j], b[j]):
                return i, j
    return None


def _segments_meet(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> bool:
    """Whether closed segments p1-p2 and q1-q2 share a point (orientation test)."""

    def side(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
        return float(np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])))

    def within(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> bool:
        return bool(np.all(np.minimum(a, b) <= c) and np.all(c <= np.maximum(a, b)))

    d1, d2, d3, d4 = side(q1, q2, p1), side(q1, q2, p2), side(p1, p2, q1), side(p1, p2, q2)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return True
    touching = ((d1, q1, q2, p1), (d2, q1, q2, p2), (d3, p1, p2, q1), (d4, p1, p2, q2))
    return any(d == 0 and within(a, b, c) for d, a, b, c in touching)


def _all_keys() -> set[str]:
    models = (Scenario, Start, Goal, Circle, Polygon, Wall, Grid, Moving, Motion)
    return {key for model in models for key in model.model_fields}


def parse_scenario(data: dict, source: str) -> Scenario:
    """Validate a scenario mapping; errors name `source`, the key path and the reason."""
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise invalid(exc, source, _all_keys()) from None


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped with fapf (the paper's figures)."""
    folder = resources.files("fapf_core") / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def scenario_path(ref: str) -> FilePath:
    """A file path for a scenario given as a path or as a built-in name."""
    path = FilePath(ref)
    if path.suffix == ".toml" or path.exists():
        return path
    names = builtin_scenarios()
    if ref not in names:
        raise ConfigError(
            ref,
            "",
            f"no such scenario file or built-in name{did_you_mean(ref, names)}; "
            f"built-in: {', '.join(names)}",
        )
    return FilePath(str(resources.files("fapf_core") / "scenarios" / f"{ref}.toml"))


def load_scenario(ref: str | FilePath) -> Scenario:
    """Read and validate a scenario TOML file (or a built-in scenario by name)."""
    path = scenario_path(str(ref))
    return parse_scenario(read_toml(path), str(path))


def wall_polygon(wall: Wall) -> np.ndarray | None:
    """A thick wall as a rectangle (4, 2), or None for a zero-thickness wall."""
    if wall.thickness == 0:
        return None
    a, b = np.asarray(wall.start, float), np.asarray(wall.end, float)
    along = (b - a) / max(np.linalg.norm(b - a), 1e-12)
    side = np.array([-along[1], along[0]]) * wall.thickness / 2
    return np.array([a + side, b + side, b - side, a - side])


def grid_boxes(grid: Grid) -> list[np.ndarray]:
    """Occupied cells merged into horizontal runs, each run a rectangle (4, 2)."""
    boxes = []
    res, (ox, oy) = grid.resolution, grid.origin
    height = len(grid.rows)
    for r, row in enumerate(grid.rows):
        y = oy + (height - 1 - r) * res
        c = 0
        while c < len(row):
            if row[c] != "#":
                c += 1
                continue
            end = c
            while end < len(row) and row[end] == "#":
                end += 1
            x0, x1 = ox + c * res, ox + end * res
            boxes.append(np.array([[x0, y], [x1, y], [x1, y + res], [x0, y + res]]))
            c = end
    return boxes
