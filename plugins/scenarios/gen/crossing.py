"""Crossing traffic: circles that cross the start-goal line where and when the robot gets there.

Each obstacle crosses the line at a point P (drawn between a quarter and three quarters of the
way), at `angle` to the robot's direction of travel, and is timed to reach P when a robot
driving the straight line at `robot_speed` does, give or take `timing`.  Mode 'once': it starts
that far before P and stops beyond the robot's lane.  Mode 'bounce': it swings back and forth
through P, on a path of at most `reach` each side, in phase with the robot's arrival.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from fapf_core.errors import ConfigError
from fapf_core.geometry import segment_distances
from fapf_core.params import param

from .common import FamilyParams, IntSpan, Layout, Mover, Span, integer, span, uniform

Modes = Annotated[tuple[Literal["bounce", "once"], ...], Field(min_length=1)]


class Params(FamilyParams):
    """gen:crossing:N: obstacles crossing the start-goal line, timed to meet the robot."""

    count: IntSpan = span((1, 3), lo=1, hi=20, description="crossing obstacles per world")
    speed: Span = span((0.1, 0.75), lo=0.01, hi=5, unit="m/s", description="obstacle speed")
    angle: Span = span(
        (30.0, 150.0), lo=5, hi=175, unit="deg", description="path vs direction of travel"
    )
    radius: Span = span((0.2, 0.5), lo=0.05, hi=2, unit="m", description="obstacle radius")
    distance: Span = span((8.0, 14.0), lo=2, hi=100, unit="m", description="start to goal")
    modes: Modes = param(
        ("bounce", "once"), description="motion modes to draw from: 'bounce', 'once'"
    )
    robot_speed: float = param(
        0.45, lo=0.01, hi=5, unit="m/s", description="robot progress speed the timing assumes"
    )
    timing: float = param(
        1.0, lo=0, hi=60, unit="s", description="meeting time spread: robot's arrival +- this"
    )
    reach: float = param(4.0, lo=0.5, hi=50, unit="m", description="bounce path, each side of P")


def _mover(rng: np.random.Generator, p: Params, length: float, lane: float) -> tuple[Mover, float]:
    """One crossing obstacle and the time it crosses the line; `lane`: the robot's half-width
    plus margin, the distance from the line its disk must reach to be out of the way."""
    radius, speed = uniform(rng, p.radius), uniform(rng, p.speed)
    alpha = np.radians(uniform(rng, p.angle))
    side = 1.0 if rng.random() < 0.5 else -1.0
    along = np.array([np.cos(alpha), side * np.sin(alpha)])  # direction of motion
    cross = np.array([length * uniform(rng, (0.25, 0.75)), 0.0])
    meet = max(cross[0] / p.robot_speed + uniform(rng, (-p.timing, p.timing)), 0.5)
    mode = p.modes[int(rng.integers(len(p.modes)))]
    clear = (radius + lane) / np.sin(alpha)  # distance along the path out of the lane
    before = speed * meet
    if mode == "once":
        ends = [cross - before * along, cross + (clear + 1.0) * along]
    else:  # crosses at odd multiples of before / speed: fold to at most `reach` each side
        folds = max(0, int(np.ceil((before / max(p.reach, 3 * clear) - 1) / 2)))
        before = before / (2 * folds + 1)
        ends = [cross - before * along, cross + max(before, clear) * along]
    return Mover(radius, np.array(ends), speed, mode), meet


def layout(rng: np.random.Generator, p: Params, footprint: float, margin: float) -> Layout:
    length = uniform(rng, p.distance)
    start, goal = np.zeros(2), np.array([length, 0.0])
    out = Layout(start, goal, 0.0, length)
    meets = []
    for _ in range(integer(rng, p.count)):
        for _attempt in range(100):  # keep every path off the start and the goal
            mover, meet = _mover(rng, p, length, footprint + margin)
            path = mover.waypoints.reshape(1, 4)
            gaps = segment_distances(np.array([start, goal]), path)
            if (gaps >= mover.radius + footprint + margin).all():
                break
        else:
            raise ConfigError(
                "sources.gen.crossing",
                "angle",
                "no obstacle path clears the start and the goal in 100 "
                "draws; widen the angle or the distance range",
            )
        out.movers.append(mover)
        meets.append(meet)
    speeds = ", ".join(f"{m.speed:.2f}" for m in out.movers)
    out.note = (
        f"{len(out.movers)} obstacle(s) crossing a {length:.1f} m start-goal line at "
        f"{speeds} m/s ({', '.join(m.mode for m in out.movers)}), meeting the robot at "
        f"{', '.join(f'{t:.0f}' for t in meets)} s"
    )
    return out.turned(2 * np.pi * rng.random())
