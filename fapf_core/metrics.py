"""Per-episode metrics, accumulated online so long batched rollouts need no stored trajectory."""

from __future__ import annotations

import numpy as np

from .interfaces import Observation, Reference, Truth
from .mathutil import wrap

Array = np.ndarray
#: rows of the accumulator: sums of the first four, running minimum, collision count
DISTANCE, TURNING, SQ_THETA, SQ_V, MIN_CLEARANCE, COLLISIONS = range(6)


class MetricsAccumulator:
    """Sums, minima and counts per episode.

    The whole batch is updated every step, and an episode's values are frozen when it ends:
    ended episodes keep stepping with the batch, and one copy at the end costs less than
    masking every update.
    """

    def __init__(self, truth: Truth, goal: Array) -> None:
        b = len(truth.pose)
        self.start = truth.pose[:, :2].copy()
        self.straight = np.maximum(np.linalg.norm(goal - self.start, axis=1), 1e-9)
        self.last = truth.pose.copy()
        self.values = np.zeros((6, b))
        self.values[MIN_CLEARANCE] = truth.clearance
        self.values[COLLISIONS] = truth.collided  # a start in contact is a contact too
        self.in_collision = truth.collided.copy()
        self.frozen = self.values.copy()
        self.step = np.empty((4, b))  # this period's distance, turn and squared errors

    def update(self, obs: Observation, ref: Reference, truth: Truth) -> None:
        """Add one control period of every episode."""
        pose, step = truth.pose, self.step
        np.hypot(pose[:, 0] - self.last[:, 0], pose[:, 1] - self.last[:, 1], out=step[DISTANCE])
        np.subtract(pose[:, 2], self.last[:, 2], out=step[TURNING])
        np.subtract(ref.theta, obs.pose[:, 2], out=step[SQ_THETA])
        step[TURNING:SQ_V] = wrap(step[TURNING:SQ_V])  # both angle differences at once
        np.subtract(ref.v, obs.velocity[:, 0], out=step[SQ_V])
        np.abs(step[TURNING], out=step[TURNING])
        np.square(step[SQ_THETA:], out=step[SQ_THETA:])
        values = self.values
        values[:4] += step
        np.minimum(values[MIN_CLEARANCE], truth.clearance, out=values[MIN_CLEARANCE])
        values[COLLISIONS] += truth.collided & ~self.in_collision
        self.in_collision = truth.collided
        self.last = pose.copy()

    def freeze(self, ended: Array) -> None:
        """Keep the values of the episodes that ended (B,) bool in this period."""
        self.frozen[:, ended] = self.values[:, ended]

    def finish(
        self, reason: Array, steps: Array, dt: float, odometry_error: Array
    ) -> dict[str, Array]:
        """The metric columns, each (B,), from the frozen values and `steps` periods each."""
        distance, turning, sq_theta, sq_v, min_clearance, collisions = self.frozen
        n = np.maximum(steps, 1)
        return {
            "success": reason == "goal",
            "reason": reason,
            "time": steps * dt,
            "distance": distance,
            "path_ratio": distance / self.straight,
            "min_clearance": min_clearance,
            "collisions": collisions.astype(int),
            "mse_velocity": sq_v / n,
            "mse_azimuth": sq_theta / n,
            "mse": (sq_v + sq_theta) / n,
            "turn_per_metre": np.where(  # undefined for a robot that never moved
                distance > 1e-6, turning / np.maximum(distance, 1e-6), np.nan
            ),
            "odometry_error": odometry_error,
        }
