"""Concave traps: a U, a V (wedge) or an L of thick walls, its opening towards the start and the
goal behind it, so that the straight way to the goal ends in the trap's pocket.

In the trap's own frame the opening is at x = 0 and the pocket (`width` x `depth`, clear of the
walls) extends along +x.  The start is inside the pocket (a fraction `inside` of the worlds,
where the robot fits) or `approach` in front of the opening at `bearing` off the trap's axis;
the goal is `behind` the back wall, anywhere across the trap's width, such that the trap is in
the robot's straight way (start and goal are drawn again until it is); the whole world is
turned by a random angle.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from fapf_core.errors import ConfigError
from fapf_core.params import param

from .common import FamilyParams, Layout, Span, span, uniform

Kinds = Annotated[tuple[Literal["U", "V", "L"], ...], Field(min_length=1)]


class Params(FamilyParams):
    """gen:trap:N: U, V and L traps of any size and orientation, the goal behind them."""

    kinds: Kinds = param(("U", "V", "L"), description="trap shapes to draw from: U, V, L")
    width: Span = span((1.5, 5.0), lo=0.2, hi=50, unit="m", description="opening, clear")
    depth: Span = span((1.5, 5.0), lo=0.2, hi=50, unit="m", description="pocket depth, clear")
    thickness: Span = span((0.1, 0.4), lo=0.01, hi=2, unit="m", description="wall thickness")
    inside: float = param(0.5, lo=0, hi=1, description="share of starts in the pocket, if room")
    approach: Span = span((1.5, 6.0), lo=0, hi=100, unit="m", description="outside start")
    bearing: Span = span(
        (-60.0, 60.0), lo=-180, hi=180, unit="deg", description="outside start vs trap axis"
    )
    behind: Span = span((1.0, 5.0), lo=0, hi=100, unit="m", description="goal behind the back")


def _corners(kind: str, width: float, depth: float, t: float) -> np.ndarray:
    """The wall polyline's corners (on the walls' centre lines) in the trap frame."""
    half, back = (width + t) / 2, depth + t / 2
    return np.array(
        {
            "U": [(0, -half), (back, -half), (back, half), (0, half)],
            "V": [(0, -half), (back, 0), (0, half)],
            "L": [(0, -half), (back, -half), (back, half)],
        }[kind],
        float,
    )


def _pocket(rng: np.random.Generator, kind: str, width: float, depth: float) -> np.ndarray:
    """Candidate points (64, 2) inside the pocket (the V's narrows towards its apex)."""
    x = depth * rng.random(64)
    half = width / 2 * ((1 - x / depth) if kind == "V" else 1.0)
    return np.column_stack((x, half * (2 * rng.random(64) - 1)))


def _start(
    rng: np.random.Generator, p: Params, out: Layout, kind: str, w: float, d: float, need: float
) -> tuple[np.ndarray, bool]:
    """A start with `need` clearance: in the pocket when drawn so and the robot fits there."""
    if rng.random() < p.inside:
        points = _pocket(rng, kind, w, d)
        fits = np.flatnonzero(out.wall_clearance(points) >= need)
        if len(fits):
            return points[fits[0]], True
    for _ in range(100):
        a, b = uniform(rng, p.approach), np.radians(uniform(rng, p.bearing))
        start = np.array([-a * np.cos(b), a * np.sin(b)])
        if out.wall_clearance(start)[0] >= need:
            return start, False
    raise ConfigError("sources.gen.trap", "approach", "no start outside clears the walls")


def _blocked(out: Layout, start: np.ndarray, goal: np.ndarray, footprint: float) -> bool:
    """Whether a robot of the footprint driving straight from start to goal meets a wall."""
    way = start + np.linspace(0, 1, 100)[:, None] * (goal - start)  # samples < 0.2 m apart
    return bool((out.wall_clearance(way) < footprint).any())


def layout(rng: np.random.Generator, p: Params, footprint: float, margin: float) -> Layout:
    kind = p.kinds[int(rng.integers(len(p.kinds)))]
    w, d, t = uniform(rng, p.width), uniform(rng, p.depth), uniform(rng, p.thickness)
    need = footprint + margin
    out = Layout(np.zeros(2), np.zeros(2), 0.0, 0.0)
    out.polyline(_corners(kind, w, d, t), t)
    for _ in range(100):  # until the goal clears the walls and the trap is in the way
        start, inside = _start(rng, p, out, kind, w, d, need)
        goal = np.array([d + t + uniform(rng, p.behind), (w / 2 + t) * (2 * rng.random() - 1)])
        if out.wall_clearance(goal)[0] >= need and _blocked(out, start, goal, footprint):
            break
    else:
        raise ConfigError(
            "sources.gen.trap", "behind", "no goal behind the trap, in the way, in 100 draws"
        )
    out.start, out.goal = start, goal
    out.heading = float(np.arctan2(*(goal - start)[::-1]))
    out.route = float(np.linalg.norm(goal - start)) + 2 * d + w  # out of the pocket, around
    where = "inside" if inside else "in front of"
    out.note = f"{kind} trap {w:.1f} m wide, {d:.1f} m deep; start {where} it, goal behind"
    return out.turned(2 * np.pi * rng.random())
