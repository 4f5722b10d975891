"""FAPF: the modified APF plus the fuzzy obstacle-avoidance layer on the front/left/right sensors.

Modes per episode:

- **APF**: the modified APF's heading and speed, unchanged, while no obstacle is critical.
- **Avoid**: entered when the fuzzy collision risk is high, or when the APF is stuck near a
  sensed obstacle (its force mostly cancelled, or pointing away from the goal).  The robot
  turns away from the obstacle towards the more open side and keeps it on the other side: the
  fuzzy turn is a yaw
  rate that moves a held reference heading, at the fuzzy speed (the paper's "the APF path is
  ignored; turn right: more speed on the left wheel").  A rate, not an offset from the current
  heading: an offset that moves with the heading would never let the azimuth loop damp the spin.
- **Axis correction**: avoidance ends once the risk is low, the robot is `leave_margin` closer
  to the goal than where it began, and no obstacle is sensed in the APF direction; the motion
  controllers then bring heading and speed back to the APF's.  This progress condition is OUR
  addition [RECON]: without a memory of where avoidance began, a reactive layer cannot leave a
  U-shaped trap.

A period of the whole batch is one compiled call: the modified APF (apf.apf_episode), the
fuzzy systems (avoidance.risk, avoidance.follow) and the modes, whose state (side, goal distance
where avoidance began, held heading) is a (B, 3) array carried from period to period.
"""

from __future__ import annotations

import math

import numpy as np

from fapf_core.interfaces import Compiled, Context, Observation, Reference
from fapf_core.jit import inline, kernel, wrap
from fapf_core.mathutil import clip
from fapf_core.params import param

from .apf import (
    BRAKE,
    COLUMNS,
    FORCE,
    FRONT,
    LEFT,
    OBSTACLES,
    RIGHT,
    ROWS,
    THETA,
    V_MAX,
    ModifiedAPF,
    ModifiedAPFParams,
    V,
    apf_episode,
    attraction,
    nearest,
    obstacle_points,
)
from .avoidance import Systems, avoidance_tables, follow, risk, systems

Array = np.ndarray
TIE = 0.05  # m or rad: readings closer than this count as equal when choosing a side
# columns of the packed parameters after the APF's
AVOID_RANGE, TRIGGER_RISK, STUCK_RATIO, RELEASE_RISK, TURN_RATE, LEAVE_MARGIN, DT = range(
    COLUMNS, COLUMNS + 7
)
RISK, SIDE = ROWS, ROWS + 1  # rows of the output after the APF's
SIDE_NOW, START_DISTANCE, HOLD = range(3)  # columns of the state
EXTRAS = {"force": FORCE, "obstacles": OBSTACLES, "risk": RISK, "side": SIDE}


class FAPFParams(ModifiedAPFParams):
    avoid_range: float = param(
        1.5,
        lo=0.2,
        hi=5.0,
        unit="m",
        tunable=True,
        description="distance normalising the avoidance inputs",
    )
    trigger_risk: float = param(
        0.5, lo=0.0, hi=1.0, description="fuzzy risk at which avoidance starts"
    )
    stuck_ratio: float = param(
        0.25,
        lo=0.0,
        hi=1.0,
        description="avoidance starts when |F| < this x |F_att| near an obstacle",
    )
    release_risk: float = param(
        0.2, lo=0.0, hi=1.0, description="avoidance may end only with the risk below this"
    )
    turn_rate: float = param(
        1.0,
        lo=0.1,
        hi=5.0,
        unit="1/s",
        description="yaw rate per radian of fuzzy turn while avoiding",
    )
    leave_margin: float = param(
        0.3,
        lo=0.0,
        hi=5.0,
        unit="m",
        description="goal-distance gain over the start of avoidance needed to leave it",
    )


class FAPF(ModifiedAPF):
    """Modified APF with the fuzzy avoidance layer and axis correction."""

    name = "fapf"
    summary = (
        "FAPF: modified APF plus fuzzy obstacle avoidance and axis correction (the paper's planner)"
    )
    Params = FAPFParams

    def reset(self, ctx: Context) -> None:
        super().reset(ctx)
        self.tables = avoidance_tables()
        # side: +1 turns left (obstacle kept on the right), -1 right, 0 not avoiding; the goal
        # distance where avoidance began; the reference heading while avoiding
        self.state = np.zeros((self.batch, 3))
        self.state[:, START_DISTANCE] = np.inf

    def columns(self) -> list[np.ndarray | float]:
        p = self.p
        return [
            *super().columns(),
            *(p.avoid_range, p.trigger_risk, p.stuck_ratio, p.release_risk, p.turn_rate),
            *(p.leave_margin, self.ctx.dt),
        ]

    def compiled(self, obs: Observation) -> Compiled | None:
        apf = super().compiled(obs)
        if apf is None:
            return None
        config, *inputs, _ = apf.arrays
        out = np.empty((SIDE + 1, len(obs.ir)))
        return Compiled((fapf_step,), (config, self.state, *self.tables, *inputs, out))

    def plan(self, obs: Observation) -> Reference:
        out = np.empty((SIDE + 1, len(obs.ir)))
        fapf_kernel(self.config, self.state, *self.tables, *self.inputs(obs), out)
        extras = {key: out[row] for key, row in EXTRAS.items()}
        return Reference(out[V], out[THETA], extras)


@kernel
def fapf_kernel(
    config: np.ndarray,
    state: np.ndarray,
    floats: np.ndarray,
    ints: np.ndarray,
    pose: np.ndarray,
    goal: np.ndarray,
    ir: np.ndarray,
    layout: np.ndarray,
    ir_max: np.ndarray,
    groups: np.ndarray,
    dist: np.ndarray,
    near: np.ndarray,
    out: np.ndarray,
) -> None:
    """One period of the FAPF for the batch: reference rows into out, the modes in state."""
    points = obstacle_points(config, pose, ir, layout, ir_max, dist, near)
    layer = systems((floats, ints))  # the avoidance systems' tables (avoidance.pack)
    for b in range(len(ir)):
        c, s = config[b], state[b]
        v, theta, force, count, brake = apf_episode(b, config, pose, goal, ir, groups, points)
        left, right = nearest(ir[b], groups[LEFT, b]), nearest(ir[b], groups[RIGHT, b])
        front = normalised(nearest(ir[b], groups[FRONT, b]), ir_max[b], c[AVOID_RANGE])
        nearer = normalised(np.minimum(left, right), ir_max[b], c[AVOID_RANGE])
        danger = risk(layer, front, nearer)
        switch_mode(
            c, s, pose[b], goal[b], ir[b], layout[0, b], left, right, danger, theta, force, count
        )
        if s[SIDE_NOW] != 0:
            followed = normalised(right if s[SIDE_NOW] > 0 else left, ir_max[b], c[AVOID_RANGE])
            v, theta = held_reference(c, s, layer, front, followed, pose[b, 2], brake)
        out[V, b], out[THETA, b], out[FORCE, b], out[OBSTACLES, b] = v, theta, force, count
        out[BRAKE, b], out[RISK, b], out[SIDE, b] = brake, danger, s[SIDE_NOW]


@kernel
def fapf_step(
    arrays: tuple[Array, Array, Array, Array, Array, Array, Array, Array, Array, Array],
    t: Array,
    pose: Array,
    velocity: Array,
    ir: Array,
    goal: Array,
    v: Array,
    theta: Array,
) -> None:
    """fapf_kernel in the calling convention of the loop's compiled path (Planner.compiled)."""
    config, state, floats, ints, layout, ir_max, groups, dist, near, out = arrays
    fapf_kernel(
        config, state, floats, ints, pose, goal, ir, layout, ir_max, groups, dist, near, out
    )
    v[:], theta[:] = out[V], out[THETA]


@inline
def switch_mode(
    c: np.ndarray,
    s: np.ndarray,
    pose: np.ndarray,
    goal: np.ndarray,
    ir: np.ndarray,
    angles: np.ndarray,
    left: float,
    right: float,
    danger: float,
    theta: float,
    force: float,
    count: int,
) -> None:
    """Begin avoiding, towards the more open side, when the risk is high or the APF is stuck
    near an obstacle (its force weak, or pointing away from the goal); leave (axis
    correction) once the risk is low, the goal nearer by leave_margin and the APF way clear."""
    x, y, heading = pose[0], pose[1], pose[2]
    d_goal = math.hypot(goal[0] - x, goal[1] - y)
    to_goal = math.atan2(goal[1] - y, goal[0] - x)
    pushed_back = math.cos(theta - to_goal) < 0  # repulsion outweighs the attraction
    weak = force < c[STUCK_RATIO] * attraction(c, d_goal)
    stuck = (weak or pushed_back) and count > 0
    if s[SIDE_NOW] == 0 and (danger >= c[TRIGGER_RISK] or stuck):
        s[SIDE_NOW] = open_side(left, right, theta - heading)
        s[START_DISTANCE], s[HOLD] = d_goal, heading
    if (
        s[SIDE_NOW] != 0
        and d_goal < s[START_DISTANCE] - c[LEAVE_MARGIN]
        and danger < c[RELEASE_RISK]
        and clear(c, ir, angles, heading, theta)
    ):
        s[SIDE_NOW] = 0.0


@inline
def held_reference(
    c: np.ndarray,
    s: np.ndarray,
    layer: Systems,
    front: float,
    followed: float,
    heading: float,
    brake: float,
) -> tuple[float, float]:
    """Speed and heading while avoiding: the fuzzy turn moves the held heading (at most 90
    degrees ahead of the robot) as a yaw rate; the fuzzy speed, slowed while the heading lags."""
    turn, speed = follow(layer, front, followed)
    step = s[SIDE_NOW] * turn * c[TURN_RATE] * c[DT]
    lead = clip(wrap(s[HOLD] + step - heading), -np.pi / 2, np.pi / 2)
    s[HOLD] = wrap(heading + lead)
    return np.minimum(speed * c[V_MAX] * np.maximum(math.cos(lead), 0.0), brake), s[HOLD]


@inline
def normalised(distance: float, ir_max: float, avoid_range: float) -> float:
    """Distance over avoid_range, at most 1; a reading at the sensor's range (nothing seen)
    is 1 too, even when the sensor reaches less far than avoid_range."""
    return 1.0 if distance >= ir_max else np.minimum(distance / avoid_range, 1.0)


@inline
def open_side(left: float, right: float, towards_apf: float) -> float:
    """The more open side; on a tie the side the APF points to; on a tie again, left."""
    if abs(left - right) > TIE:
        return math.copysign(1.0, left - right)
    towards_apf = wrap(towards_apf)
    return math.copysign(1.0, towards_apf) if abs(towards_apf) > TIE else 1.0


@inline
def clear(c: np.ndarray, ir: np.ndarray, angles: np.ndarray, heading: float, theta: float) -> bool:
    """No obstacle within avoid_range on the rays within 45 degrees of the APF heading, and
    the APF heading not behind the robot."""
    if not abs(wrap(theta - heading)) <= np.pi / 2:
        return False
    for k in range(len(ir)):
        if ir[k] < c[AVOID_RANGE] and abs(wrap(heading + angles[k] - theta)) <= np.pi / 4 + 1e-9:
            return False
    return True
