"""What the generated families share: [low, high] range settings, the layout of one world
(walls, circles, moving obstacles, a grid) and its translation into a validated Scenario."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import Field, ValidationInfo, field_validator

from fapf_core.geometry import segment_distances
from fapf_core.params import Params
from fapf_core.scenario import Scenario, parse_scenario

Array = np.ndarray
Span = tuple[float, float]
IntSpan = tuple[int, int]
PAD = 2.0  # m of open space between the outermost geometry and the world bounds


def span(default: tuple, *, lo: float, hi: float, unit: str = "", description: str) -> Any:
    """Declare a [low, high] range setting: each world draws its value between low and high,
    and lo <= low <= high <= hi."""
    extra = {"unit": unit, "tunable": False, "lo": lo, "hi": hi}
    return Field(default, description=description, json_schema_extra=extra)  # type: ignore[arg-type]


class FamilyParams(Params):
    """Base of a family's settings: every [low, high] range is ordered and within its bounds."""

    @field_validator("*")
    @classmethod
    def _ordered(cls, value: Any, info: ValidationInfo) -> Any:
        extra = cls.model_fields[str(info.field_name)].json_schema_extra
        if isinstance(value, tuple) and isinstance(extra, dict) and extra.get("lo") is not None:
            lo, hi = extra["lo"], extra["hi"]
            if not lo <= value[0] <= value[1] <= hi:
                raise ValueError(
                    f"expected [low, high] with {lo} <= low <= high <= {hi}, got {value}"
                )
        return value


def uniform(rng: np.random.Generator, bounds: Span) -> float:
    return float(bounds[0] + (bounds[1] - bounds[0]) * rng.random())


def integer(rng: np.random.Generator, bounds: IntSpan) -> int:
    return int(rng.integers(bounds[0], bounds[1] + 1))


def rotation(angle: float) -> Array:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


@dataclass
class Mover:
    """A circle moving at constant speed along waypoints (mode 'once' or 'bounce')."""

    radius: float
    waypoints: Array  # (n, 2)
    speed: float
    mode: str


@dataclass
class Layout:
    """One generated world before it becomes a Scenario: what is where, and how far the robot
    has to drive (`route`, for the time limit)."""

    start: Array
    goal: Array
    heading: float  # nominal start heading (rad)
    route: float  # m
    note: str = ""  # the description: what was drawn
    walls: Array = field(default_factory=lambda: np.zeros((0, 5)))  # x0, y0, x1, y1, thickness
    circles: Array = field(default_factory=lambda: np.zeros((0, 3)))  # x, y, radius
    movers: list[Mover] = field(default_factory=list)
    grid: dict | None = None  # a Scenario grid table, axis-aligned (never rotated)

    def wall(self, a: Array, b: Array, thickness: float) -> None:
        self.walls = np.vstack((self.walls, [*a, *b, thickness]))

    def polyline(self, points: Array, thickness: float, *, closed: bool = False) -> None:
        """Thick walls along `points` (and back to the first if `closed`), with a circle
        filling each joint."""
        if closed:
            points = np.vstack((points, points[:1]))
        t = np.full((len(points) - 1, 1), thickness)
        self.walls = np.vstack((self.walls, np.hstack((points[:-1], points[1:], t))))
        joints = points[:-1] if closed else points[1:-1]
        radii = np.full((len(joints), 1), thickness / 2)
        self.circles = np.vstack((self.circles, np.hstack((joints, radii))))

    def wall_clearance(self, points: Array) -> Array:
        """Distance (P,) from points to the nearest wall face or circle (inf without any)."""
        points = np.atleast_2d(points)
        out = np.full(len(points), np.inf)
        if len(self.walls):
            gaps = segment_distances(points, self.walls[:, :4]) - self.walls[:, 4] / 2
            out = np.minimum(out, gaps.min(axis=1))
        if len(self.circles):
            gaps = np.linalg.norm(points[:, None] - self.circles[None, :, :2], axis=2)
            out = np.minimum(out, (gaps - self.circles[:, 2]).min(axis=1))
        return out

    def turned(self, angle: float) -> Layout:
        """The same layout rotated by `angle` about the origin (worlds without a grid)."""
        rot = rotation(angle).T
        walls = np.hstack((self.walls[:, :2] @ rot, self.walls[:, 2:4] @ rot, self.walls[:, 4:]))
        return Layout(
            start=self.start @ rot,
            goal=self.goal @ rot,
            heading=self.heading + angle,
            route=self.route,
            note=self.note,
            walls=walls,
            circles=np.hstack((self.circles[:, :2] @ rot, self.circles[:, 2:])),
            movers=[Mover(m.radius, m.waypoints @ rot, m.speed, m.mode) for m in self.movers],
        )

    def bounds(self) -> list[float]:
        """The box around everything, PAD beyond (the grid's own extent when there is one)."""
        if self.grid is not None:
            (ox, oy), res, rows = self.grid["origin"], self.grid["resolution"], self.grid["rows"]
            return [ox, oy, ox + res * len(rows[0]), oy + res * len(rows)]
        w, c = self.walls, self.circles
        points = [self.start, self.goal, w[:, :2], w[:, 2:4], c[:, :2]]
        points += [m.waypoints for m in self.movers]
        pads = [np.zeros(2), w[:, 4], w[:, 4], c[:, 2]]
        pads += [np.full(len(m.waypoints), m.radius) for m in self.movers]
        xy, pad = np.vstack(points), np.concatenate(pads)[:, None]
        return _rounded(np.concatenate(((xy - pad).min(0) - PAD, (xy + pad).max(0) + PAD)))


def _rounded(values: Array | list[float]) -> list:
    """Coordinates to the micrometre: the same text on every machine, whatever its libm."""
    return np.round(np.asarray(values, float), 6).tolist()


def to_scenario(
    layout: Layout, label: str, heading: float, time_limit: float, tolerance: float, seed: int
) -> Scenario:
    """The validated Scenario of a layout; `heading` is the start heading (rad)."""
    heading = float(np.angle(np.exp(1j * heading)))
    data: dict[str, Any] = {
        "name": label.replace(":", "_"),
        "description": layout.note,
        "provenance": f"generated by fapf: {label} with seed {seed}",
        "bounds": layout.bounds(),
        "time_limit": round(time_limit, 6),
        "start": {"pose": _rounded([*layout.start, heading])},
        "goal": {"position": _rounded(layout.goal), "tolerance": tolerance},
        "walls": [
            {"start": w[:2], "end": w[2:4], "thickness": w[4]} for w in _rounded(layout.walls)
        ],
        "circles": [{"center": c[:2], "radius": c[2]} for c in _rounded(layout.circles)],
        "moving": [
            {
                "radius": round(m.radius, 6),
                "motion": {
                    "kind": "waypoints",
                    "speed": round(m.speed, 6),
                    "waypoints": _rounded(m.waypoints),
                    "mode": m.mode,
                },
            }
            for m in layout.movers
        ],
    }
    if layout.grid is not None:
        data["grid"] = layout.grid
    return parse_scenario(data, label)
