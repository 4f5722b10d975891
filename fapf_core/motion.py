"""Paths of moving obstacles and moving goals, precomputed on a time grid and interpolated."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .jit import kernel

Array = np.ndarray


@kernel
def interp(t: float, times: Array, values: Array) -> float:
    """values at time t, linear between the sorted `times` and held beyond them: np.interp's
    result for one t, to the bit (its search, its formula and its fallback when that is NaN)."""
    last = len(times) - 1
    if math.isnan(t):
        return t
    if t > times[last]:
        return values[last]
    if t < times[0]:
        return values[0]
    lo, hi = 0, last + 1  # find the last j with times[j] <= t
    while lo < hi:
        mid = lo + (hi - lo) // 2
        if t >= times[mid]:
            lo = mid + 1
        else:
            hi = mid
    j = lo - 1
    if j == last or times[j] == t:
        return values[j]
    slope = (values[j + 1] - values[j]) / (times[j + 1] - times[j])
    out = slope * (t - times[j]) + values[j]
    if math.isnan(out):
        out = slope * (t - times[j + 1]) + values[j + 1]
        if math.isnan(out) and values[j] == values[j + 1]:
            out = values[j]
    return out


@dataclass(frozen=True)
class Path:
    """Positions (T, 2) at times (T,); position(t) interpolates, holding the last point."""

    times: Array
    points: Array

    def position(self, t: float) -> Array:
        x, y = self.points[:, 0], self.points[:, 1]
        t = float(t)
        return np.array([interp(t, self.times, x), interp(t, self.times, y)])


def waypoint_path(points: Array, speed: float, mode: str, horizon: float) -> Path:
    """Constant-speed motion along waypoints: 'once' stops at the end; 'loop', 'bounce' repeat."""
    points = np.asarray(points, dtype=float)
    if mode == "bounce":
        points = np.vstack((points, points[-2::-1]))
    elif mode == "loop":
        points = np.vstack((points, points[:1]))
    legs = np.linalg.norm(np.diff(points, axis=0), axis=1)
    times = np.concatenate(([0.0], np.cumsum(legs) / speed))
    if mode == "once" or times[-1] <= 0:
        return Path(times, points)
    repeats = int(np.ceil(horizon / times[-1])) + 1
    all_times = np.concatenate(
        [times[:-1] + k * times[-1] for k in range(repeats)] + [[repeats * times[-1]]]
    )
    all_points = np.vstack([points[:-1]] * repeats + [points[-1:]])
    return Path(all_times, all_points)


def random_walk_path(
    start: Array,
    speed: float,
    turn_std: float,
    box: Array,
    seed: int,
    horizon: float,
    dt: float = 0.1,
) -> Path:
    """A seeded random walk at constant speed whose heading diffuses and reflects off `box`."""
    rng = np.random.default_rng(seed)
    steps = int(np.ceil(horizon / dt)) + 1
    heading = rng.uniform(-np.pi, np.pi)
    points = np.empty((steps, 2))
    points[0] = start
    lo, hi = np.asarray(box[:2], float), np.asarray(box[2:], float)
    for k in range(1, steps):
        heading += turn_std * np.sqrt(dt) * rng.standard_normal()
        step = speed * dt * np.array([np.cos(heading), np.sin(heading)])
        nxt = points[k - 1] + step
        for axis in range(2):
            if not lo[axis] <= nxt[axis] <= hi[axis]:
                step[axis] = -step[axis]
        heading = np.arctan2(step[1], step[0])
        points[k] = np.clip(points[k - 1] + step, lo, hi)
    return Path(np.arange(steps) * dt, points)
