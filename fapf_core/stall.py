"""Stall detection: the local-minimum case, where a robot stops making headway for good.

An episode makes headway while it gets `progress` metres closer to the goal than ever before,
or moves more than `radius` metres away from where it last made headway (escaping a trap often
means first moving away from the goal).  Without headway for `window` seconds, it has stalled.

A batch's state is one (ROWS, B) array, which the loop's bookkeeping kernel (fapf_core.episode)
updates with `stalled` every period of every episode still running.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel

Array = np.ndarray
#: rows of the state: the closest the episode came to the goal, where (x, y) and when (s) it
#: last made headway
BEST, ANCHOR_X, ANCHOR_Y, SINCE = range(4)
ROWS = 4


def start(position: Array, d_goal: Array) -> Array:
    """The state (ROWS, B) of episodes at `position` (B, 2), `d_goal` (B,) from the goal, t = 0."""
    state = np.zeros((ROWS, len(d_goal)))
    state[BEST] = d_goal
    state[ANCHOR_X : ANCHOR_Y + 1] = position.T
    return state


@kernel
def stalled(
    state: Array,
    b: int,
    t: float,
    x: float,
    y: float,
    d_goal: float,
    progress: float,
    radius: float,
    window: float,
) -> bool:
    """Record episode b at (x, y), `d_goal` from the goal, at time t; True once it has stalled."""
    closer = d_goal < state[BEST, b] - progress
    moved = math.hypot(x - state[ANCHOR_X, b], y - state[ANCHOR_Y, b]) > radius
    if closer:
        state[BEST, b] = d_goal
    if closer or moved:
        state[ANCHOR_X, b], state[ANCHOR_Y, b], state[SINCE, b] = x, y, t
    return t - state[SINCE, b] > window
