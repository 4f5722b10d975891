"""Per-episode metrics, accumulated online so long batched rollouts need no stored trajectory."""

from __future__ import annotations

import numpy as np

from .interfaces import Observation, Reference, Truth
from .mathutil import wrap

Array = np.ndarray


class MetricsAccumulator:
    """Sums, minima and counts per episode, updated only while an episode is active."""

    def __init__(self, truth: Truth, goal: Array) -> None:
        b = len(truth.pose)
        self.start = truth.pose[:, :2].copy()
        self.straight = np.maximum(np.linalg.norm(goal - self.start, axis=1), 1e-9)
        self.last = truth.pose.copy()
        self.distance = np.zeros(b)
        self.turning = np.zeros(b)
        self.sq_v = np.zeros(b)
        self.sq_theta = np.zeros(b)
        self.steps = np.zeros(b, dtype=int)
        self.min_clearance = truth.clearance.copy()
        self.collisions = np.zeros(b, dtype=int)
        self.in_collision = truth.collided.copy()

    def update(self, active: Array, obs: Observation, ref: Reference, truth: Truth) -> None:
        """Add one control period of the active episodes."""
        a = active.astype(float)
        step = np.linalg.norm(truth.pose[:, :2] - self.last[:, :2], axis=1)
        self.distance += a * step
        self.turning += a * np.abs(wrap(truth.pose[:, 2] - self.last[:, 2]))
        self.sq_v += a * (ref.v - obs.velocity[:, 0]) ** 2
        self.sq_theta += a * wrap(ref.theta - obs.pose[:, 2]) ** 2
        self.steps += active
        self.min_clearance = np.where(
            active, np.minimum(self.min_clearance, truth.clearance), self.min_clearance
        )
        self.collisions += active & truth.collided & ~self.in_collision
        self.in_collision = truth.collided
        self.last = truth.pose.copy()

    def finish(self, reason: Array, elapsed: Array, odometry_error: Array) -> dict[str, Array]:
        """The metric columns, each (B,)."""
        n = np.maximum(self.steps, 1)
        return {
            "success": reason == "goal",
            "reason": reason,
            "time": elapsed,
            "distance": self.distance,
            "path_ratio": self.distance / self.straight,
            "min_clearance": self.min_clearance,
            "collisions": self.collisions,
            "mse_velocity": self.sq_v / n,
            "mse_azimuth": self.sq_theta / n,
            "mse": (self.sq_v + self.sq_theta) / n,
            "turn_per_metre": self.turning / np.maximum(self.distance, 1e-9),
            "odometry_error": odometry_error,
        }
