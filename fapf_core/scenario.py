"""Scenario files: TOML data validated with pydantic, compiled into a World of circles/segments."""

from __future__ import annotations

from importlib import resources
from pathlib import Path as FilePath
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .errors import ConfigError, did_you_mean
from .tomlio import invalid, read_toml

Point = tuple[float, float]
Positive = Annotated[float, Field(gt=0)]


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Motion(Model):
    """How a moving obstacle or goal moves: along waypoints, or a seeded random walk."""

    kind: Literal["waypoints", "random_walk"]
    speed: Annotated[float, Field(ge=0)] = Field(description="m/s")
    waypoints: list[Point] = Field(default_factory=list)
    mode: Literal["once", "loop", "bounce"] = "bounce"
    turn_std: Annotated[float, Field(ge=0)] = Field(0.5, description="rad/sqrt(s), random walk")
    box: tuple[float, float, float, float] | None = Field(None, description="random walk limits")
    seed: int = 0

    @model_validator(mode="after")
    def _enough_waypoints(self) -> Motion:
        if self.kind == "waypoints" and len(self.waypoints) < 2:
            raise ValueError("a waypoints motion needs at least 2 waypoints")
        return self


class Circle(Model):
    center: Point
    radius: Positive


class Polygon(Model):
    vertices: list[Point] = Field(min_length=3)


class Wall(Model):
    start: Point
    end: Point
    thickness: Annotated[float, Field(ge=0)] = 0.0


class Grid(Model):
    """Occupancy grid: rows of text, '#' occupied, top row first; cell (0, 0) at `origin`."""

    origin: Point = (0.0, 0.0)
    resolution: Positive
    rows: list[str] = Field(min_length=1)


class Moving(Model):
    radius: Positive
    start: Point | None = None
    motion: Motion


class Start(Model):
    pose: tuple[float, float, float]


class Goal(Model):
    position: Point
    tolerance: Positive = 0.15
    motion: Motion | None = None


class Scenario(Model):
    """One navigation task: world, obstacles, start, goal, limits."""

    name: str
    description: str = ""
    provenance: str = Field("", description="where the layout comes from (paper or ours)")
    bounds: tuple[float, float, float, float]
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
        return self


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
