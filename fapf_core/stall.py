"""Stall detection: the local-minimum case, where a robot stops making headway for good.

An episode makes headway while it gets `progress` metres closer to the goal than ever before,
or moves more than `radius` metres away from where it last made headway (escaping a trap often
means first moving away from the goal).  Without headway for `window` seconds, it has stalled.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray


class StallDetector:
    """Per-episode headway bookkeeping for a batch."""

    def __init__(
        self, position: Array, d_goal: Array, progress: float, radius: float, window: float
    ) -> None:
        self.best = d_goal.copy()
        self.anchor = position.copy()
        self.since = np.zeros(len(d_goal))
        self.progress, self.radius, self.window = progress, radius, window

    def update(self, t: float, position: Array, d_goal: Array) -> Array:
        """Record the state at time t; True (B,) where an episode has stalled."""
        closer = d_goal < self.best - self.progress
        moved = np.hypot(*(position - self.anchor).T) > self.radius
        headway = closer | moved
        self.best = np.where(closer, d_goal, self.best)
        self.anchor = np.where(headway[:, None], position, self.anchor)
        self.since = np.where(headway, t, self.since)
        return t - self.since > self.window
