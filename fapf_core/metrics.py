"""Per-episode metrics, accumulated online so long batched rollouts need no stored trajectory.

A batch's accumulator is one (ROWS, B) array: the sums, the running minimum and the contact
count of each episode, and what the next period's update needs (the true pose at the end of the
last period, whether it ended in contact).  The loop's bookkeeping kernel (fapf_core.episode)
adds each period of the episodes still running with `accumulate`, so an ended episode keeps the
values it ended with; `finish` turns the accumulator into the metric columns.
"""

from __future__ import annotations

import math

import numpy as np

from .interfaces import Truth
from .jit import kernel, minimum, wrap

Array = np.ndarray
#: rows of the accumulator: sums of the first four, running minimum, contact count; whether the
#: footprint ended the last period in contact, the true pose (x, y, theta) at its end; the
#: straight-line distance from the start to the goal
DISTANCE, TURNING, SQ_THETA, SQ_V, MIN_CLEARANCE, COLLISIONS = range(6)
IN_CONTACT, X, Y, THETA, STRAIGHT = range(6, 11)
ROWS = 11


def start(truth: Truth, goal: Array) -> Array:
    """The accumulator (ROWS, B) of a batch that starts in state `truth`, heading for `goal`."""
    acc = np.zeros((ROWS, len(truth.pose)))
    acc[STRAIGHT] = np.maximum(np.linalg.norm(goal - truth.pose[:, :2], axis=1), 1e-9)
    acc[MIN_CLEARANCE] = truth.clearance
    acc[COLLISIONS] = truth.collided  # a start in contact is a contact too
    acc[IN_CONTACT] = truth.collided
    acc[X : THETA + 1] = truth.pose.T
    return acc


@kernel
def accumulate(
    acc: Array,
    b: int,
    pose: Array,
    collided: Array,
    clearance: Array,
    odometry: Array,
    velocity: Array,
    ref_v: Array,
    ref_theta: Array,
) -> None:
    """Add episode b's last period: its true state at the end (`pose`, `collided`, `clearance`)
    and what its planner and controller saw and aimed for (`odometry`, `velocity`, `ref_*`)."""
    x, y, theta = pose[b, 0], pose[b, 1], pose[b, 2]
    acc[DISTANCE, b] += math.hypot(x - acc[X, b], y - acc[Y, b])
    acc[TURNING, b] += abs(wrap(theta - acc[THETA, b]))
    azimuth = wrap(ref_theta[b] - odometry[b, 2])
    acc[SQ_THETA, b] += azimuth * azimuth
    speed = ref_v[b] - velocity[b, 0]
    acc[SQ_V, b] += speed * speed
    acc[MIN_CLEARANCE, b] = minimum(acc[MIN_CLEARANCE, b], clearance[b])
    contact = bool(collided[b])
    if contact and acc[IN_CONTACT, b] == 0.0:
        acc[COLLISIONS, b] += 1.0
    acc[IN_CONTACT, b] = 1.0 if contact else 0.0
    acc[X, b], acc[Y, b], acc[THETA, b] = x, y, theta


def finish(
    acc: Array, reason: Array, steps: Array, dt: float, odometry_error: Array
) -> dict[str, Array]:
    """The metric columns, each (B,), of episodes that ran `steps` periods each."""
    distance, turning, sq_theta, sq_v, min_clearance, collisions = acc[:IN_CONTACT]
    n = np.maximum(steps, 1)
    return {
        "success": reason == "goal",
        "reason": reason,
        "time": steps * dt,
        "distance": distance,
        "path_ratio": distance / acc[STRAIGHT],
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
