"""A period's bookkeeping of the whole batch: metrics, stall detection and why each episode ended.

The loop keeps one (ROWS, B) state: the metrics' accumulator (fapf_core.metrics), the stall
detector's (fapf_core.stall) and its own rows.  `bookkeeping` updates it after each period in one
compiled call, which both the Python loop and the compiled one (fapf_core.fused) make; an episode
that ended keeps its values while the batch steps on without it.
"""

from __future__ import annotations

import math

import numpy as np

from . import metrics, stall
from .interfaces import Truth
from .jit import kernel

Array = np.ndarray
REASONS = ("goal", "collision", "out_of_bounds", "stall", "timeout", "invalid")
#: rows of the loop's own state, after the metrics' and the stall detector's: why each episode
#: ended (0 while it runs, else 1 + its index in REASONS), after how many periods, and its
#: odometry position error (x, y) at the start of its last period
REASON, END_STEP, ERROR_X, ERROR_Y = range(4)
STALL = metrics.ROWS  # first row of the stall detector's state
ENDS = STALL + stall.ROWS  # first row of the loop's own
ROWS = ENDS + 4
GOAL, COLLISION, OUTSIDE, STALLED, TIMEOUT, INVALID = range(1, 7)  # 1 + index in REASONS


def start(truth: Truth, goal: Array) -> Array:
    """The state (ROWS, B) of a batch that starts in `truth`, heading for `goal` (2,)."""
    position = truth.pose[:, :2]
    state = np.zeros((ROWS, len(position)))
    state[:STALL] = metrics.start(truth, goal)
    state[STALL:ENDS] = stall.start(position, np.linalg.norm(position - goal, axis=1))
    return state


@kernel
def bookkeeping(
    state: Array,
    limits: Array,
    step: int,
    t: float,
    goal: Array,
    pose: Array,
    collided: Array,
    clearance: Array,
    odometry: Array,
    velocity: Array,
    ref_v: Array,
    ref_theta: Array,
    command: Array,
) -> int:
    """One period's metrics, stall detection and endings for every episode still running: the
    true state at its end (`pose`, `collided`, `clearance`, at time t after `step` periods),
    what was sensed (`odometry`, `velocity`), aimed for (`ref_*`) and commanded in it.
    `limits` holds goal tolerance, bounds (x_lo, y_lo, x_hi, y_hi), stall progress, radius
    and window.
    Returns how many episodes still run."""
    acc, headway, ends = state[:STALL], state[STALL:ENDS], state[ENDS:]
    tolerance, x_lo, y_lo, x_hi, y_hi = limits[0], limits[1], limits[2], limits[3], limits[4]
    progress, radius, window = limits[5], limits[6], limits[7]
    running = 0
    for b in range(state.shape[1]):
        if ends[REASON, b] != 0.0:
            continue
        ends[ERROR_X, b] = odometry[b, 0] - acc[metrics.X, b]
        ends[ERROR_Y, b] = odometry[b, 1] - acc[metrics.Y, b]
        finite = math.isfinite(ref_v[b]) and math.isfinite(ref_theta[b])
        if not (finite and math.isfinite(command[b, 0]) and math.isfinite(command[b, 1])):
            ends[REASON, b], ends[END_STEP, b] = INVALID, step - 1  # this period did not count
            continue
        metrics.accumulate(acc, b, pose, collided, clearance, odometry, velocity, ref_v, ref_theta)
        x, y = pose[b, 0], pose[b, 1]
        d_goal = math.hypot(x - goal[0], y - goal[1])
        stuck = stall.stalled(headway, b, t, x, y, d_goal, progress, radius, window)
        if d_goal <= tolerance:
            ends[REASON, b] = GOAL
        elif collided[b]:
            ends[REASON, b] = COLLISION
        elif x < x_lo or y < y_lo or x > x_hi or y > y_hi:
            ends[REASON, b] = OUTSIDE
        elif stuck:
            ends[REASON, b] = STALLED
        else:
            running += 1
            continue
        ends[END_STEP, b] = step
    return running


def finish(state: Array, periods: int, dt: float) -> tuple[Array, Array, dict[str, Array]]:
    """Why each episode ended (text), after how many periods, and its metrics, once the loop
    stopped after `periods`: episodes still running then timed out."""
    ends = state[ENDS:]
    timeout = ends[REASON] == 0
    ends[REASON, timeout], ends[END_STEP, timeout] = TIMEOUT, periods
    reason = np.array(REASONS, dtype=object)[ends[REASON].astype(int) - 1].astype(str)
    end_step = ends[END_STEP].astype(int)
    odometry_error = np.hypot(ends[ERROR_X], ends[ERROR_Y])
    return reason, end_step, metrics.finish(state[:STALL], reason, end_step, dt, odometry_error)
