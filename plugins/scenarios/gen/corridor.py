"""Corridors and doorways: a walled corridor of straight legs joined by turns, closed at both
ends, the start at one end and the goal at the other, with doorways (cross walls with one gap)
on its legs.  Every width is clear (between wall faces) and at least the robot's width plus the
margin, so a robot that fits can always get through.
"""

from __future__ import annotations

import numpy as np

from fapf_core.errors import ConfigError
from fapf_core.geometry import segment_distances
from fapf_core.params import param

from .common import FamilyParams, IntSpan, Layout, Span, integer, span, uniform

END = 1.0  # m of corridor behind the start and beyond the goal


class Params(FamilyParams):
    """gen:corridor:N: walled corridors with turns and doorways, start and goal at its ends."""

    turns: IntSpan = span((0, 3), lo=0, hi=10, description="turns per corridor")
    turn: Span = span((30.0, 90.0), lo=0, hi=90, unit="deg", description="angle of a turn")
    leg: Span = span((3.0, 8.0), lo=1, hi=100, unit="m", description="length of a straight leg")
    width: Span = span((1.0, 2.5), lo=0.1, hi=20, unit="m", description="corridor, clear")
    doors: IntSpan = span((0, 2), lo=0, hi=10, description="doorways per corridor (as fit)")
    door: Span = span((0.8, 1.4), lo=0.1, hi=20, unit="m", description="doorway gap, clear")
    thickness: float = param(0.15, lo=0.01, hi=2, unit="m", description="wall thickness")


def _check(p: Params, footprint: float, margin: float) -> None:
    """Refuse widths a robot of this footprint could not pass, naming the setting."""
    narrowest = 2 * footprint + margin
    for name in ("width", "door"):
        low = getattr(p, name)[0]
        if low < narrowest:
            raise ConfigError(
                "sources.gen.corridor",
                name,
                f"low end {low:g} m is narrower than the robot's width plus margin "
                f"(2 x footprint + margin = {narrowest:g} m)",
            )


def _clear_of_itself(centre: np.ndarray, spacing: float) -> bool:
    """Whether legs that do not meet keep `spacing` between their centre lines."""
    legs = np.hstack((centre[:-1], centre[1:]))
    for i in range(len(legs) - 2):
        samples = centre[i] + np.linspace(0, 1, 20)[:, None] * (centre[i + 1] - centre[i])
        if segment_distances(samples, legs[i + 2 :]).min() < spacing:
            return False
    return True


def _offsets(centre: np.ndarray) -> np.ndarray:
    """Per centre-line point, the mitred unit-distance offset to the left (m, 2)."""
    along = np.diff(centre, axis=0)
    along /= np.linalg.norm(along, axis=1, keepdims=True)
    normal = np.column_stack((-along[:, 1], along[:, 0]))
    inner = (normal[:-1] + normal[1:]) / (1 + (normal[:-1] * normal[1:]).sum(1, keepdims=True))
    return np.vstack((normal[:1], inner, normal[-1:]))


def _door(
    rng: np.random.Generator,
    p: Params,
    out: Layout,
    at: np.ndarray,
    along: np.ndarray,
    width: float,
) -> float:
    """Cross walls at `at` leaving one gap, narrower than the corridor, somewhere across; the
    gap's clear width."""
    gap = uniform(rng, (p.door[0], min(p.door[1], width)))
    middle = (width - gap) / 2 * (2 * rng.random() - 1)
    normal, half, t = np.array([-along[1], along[0]]), (width + p.thickness) / 2, p.thickness
    for a, b in ((-half, middle - gap / 2), (middle + gap / 2, half)):
        if b - a > t / 2 + 1e-9:  # a stub that reaches out of the side wall
            out.wall(at + a * normal, at + b * normal, t)
    return gap


def _extended(centre: np.ndarray) -> np.ndarray:
    """The centre line with END more corridor behind the start and beyond the goal."""
    out = centre.copy()
    for end, inner in ((0, 1), (-1, -2)):
        away = centre[end] - centre[inner]
        out[end] += END * away / np.linalg.norm(away)
    return out


def _legs(rng: np.random.Generator, p: Params, spacing: float) -> tuple[np.ndarray, list]:
    """Centre-line points of the legs (start first) and the signed turns (deg)."""
    count = integer(rng, p.turns)
    for _ in range(100):
        turns = [uniform(rng, p.turn) * (1 if rng.random() < 0.5 else -1) for _ in range(count)]
        heading = np.radians(np.concatenate(([0.0], np.cumsum(turns))))
        steps = np.array([uniform(rng, p.leg) for _ in heading])
        legs = steps[:, None] * np.column_stack((np.cos(heading), np.sin(heading)))
        centre = np.vstack((np.zeros(2), np.cumsum(legs, axis=0)))
        if _clear_of_itself(_extended(centre), spacing):
            return centre, turns
    raise ConfigError(
        "sources.gen.corridor", "turns", "no corridor that misses itself in 100 draws"
    )


def _doors(
    rng: np.random.Generator,
    p: Params,
    out: Layout,
    centre: np.ndarray,
    turns: list[float],
    width: float,
    need: float,
) -> list[float]:
    """Doorways on legs long enough for one between their turns, the start and the goal,
    at least 1 m apart, in corridors wider than the narrowest door; their clear gaps."""
    along = np.diff(centre, axis=0)
    lengths = np.linalg.norm(along, axis=1)
    corners = (width / 2 + p.thickness) * np.tan(np.radians(np.abs([0, *turns, 0])) / 2)
    placed: list[tuple[np.ndarray, float]] = []
    for _ in range(integer(rng, p.doors)):
        leg = int(rng.integers(len(lengths)))
        lo, hi = corners[leg] + need, lengths[leg] - corners[leg + 1] - need
        at = centre[leg] + uniform(rng, (lo, hi)) * along[leg] / lengths[leg]
        apart = all(np.linalg.norm(at - a) > 1.0 for a, _ in placed)
        if hi > lo and apart and p.door[0] < width:
            placed.append((at, _door(rng, p, out, at, along[leg] / lengths[leg], width)))
    return [gap for _, gap in placed]


def layout(rng: np.random.Generator, p: Params, footprint: float, margin: float) -> Layout:
    _check(p, footprint, margin)
    width, t = uniform(rng, p.width), p.thickness
    centre, turns = _legs(rng, p, width + 2 * t + 0.5)
    ends = _extended(centre)
    side = (width + t) / 2 * _offsets(ends)
    route = float(np.linalg.norm(np.diff(centre, axis=0), axis=1).sum())
    out = Layout(centre[0], centre[-1], 0.0, route)
    out.polyline(np.vstack((ends + side, (ends - side)[::-1])), t, closed=True)
    gaps = _doors(rng, p, out, centre, turns, width, t + footprint + margin)
    shape = f"turns {', '.join(f'{a:+.0f}' for a in turns)} deg" if turns else "straight"
    doors = f"doorways {', '.join(f'{g:.2f}' for g in gaps)} m" if gaps else "no doorway"
    out.note = f"corridor {width:.2f} m wide, {shape}, {doors}"
    return out.turned(2 * np.pi * rng.random())
