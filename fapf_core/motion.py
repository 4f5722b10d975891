"""Paths of moving obstacles and moving goals, precomputed on a time grid and interpolated."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Array = np.ndarray


@dataclass(frozen=True)
class Path:
    """Positions (T, 2) at times (T,); position(t) interpolates, holding the last point."""

    times: Array
    points: Array

    def position(self, t: float) -> Array:
        return np.array(
            [
                np.interp(t, self.times, self.points[:, 0]),
                np.interp(t, self.times, self.points[:, 1]),
            ]
        )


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
