"""One control period of the simulated robot, compiled: the kernels behind SimRobot.

Each episode is one row of two blocks: its state (B, RANGES + K), advanced by `act`, and its
constants (B, IR_COS + 2 K), packed at reset (sim.py); both are read by column below.  `act`
applies a command for one period (dynamics or kinematics, exact arc, encoders, odometry,
velocity filter) and scans the world at the new pose and time, noting where the goal is;
`sense` turns the scan into IR readings (noise, footprint, clipping) and copies out the
odometry and the goal; `truth` copies out the true pose and the footprint's clearance.
`sense_step`, `act_step` and `truth_step` are the same in the calling convention of the loop's
compiled path (fapf_core.fused), over the robot's arrays packed in one tuple (`Arrays`), and
what SimRobot calls: the clock (t, periods) is advanced in the kernel, as the loop needs.
"""

from __future__ import annotations

import math

import numpy as np

from fapf_core import noise
from fapf_core.jit import kernel, wrap
from fapf_core.world_kernels import goal_position, unpack
from fapf_core.world_kernels import scan as scan_world

Array = np.ndarray

# state columns
POSE = 0  # true x, y, theta
XU = 3  # the model's v, omega, theta, then the applied command (right, left)
WHEELS = 8  # wheel angles, rad (right, left)
COUNTS = 10  # encoder counts (right, left)
ODOM = 12  # odometry x, y, theta
MEASURED = 15  # filtered v, omega from the encoders
CLEARANCE = 17  # of the robot's centre
GOAL = 18  # goal position x, y
RANGES = 20  # (K,) from the robot's centre along each ray

# constant columns
U_MAX, FOOT, IR_LOW, IR_HIGH, NOISE_STD = 0, 1, 2, 3, 4
MAX_RANGE = 5  # circles whose surface lies further from the centre are not cast
REACH = 6  # segments crossed further away cannot show in a reading, whatever its noise
WHEEL_RADIUS, HALF_TRACK, COUNTS_PER_RAD, PER_WHEEL_RADIUS = 7, 8, 9, 10
COUNT_FORWARD, COUNT_TURN, FILTER_KEEP, FILTER_GAIN = 11, 12, 13, 14  # odometry per count
ABD = 15  # (15,) the 3 x 5 matrix [Ad Bd] of the dynamic model, row by row
IR_COS = 30  # (K,) cos, then (K,) sin of the sensor directions relative to the heading
T, STEP = 0, 1  # the clock: time and periods since reset
#: what the step kernels take: state, constants, seeds, clock, dt, dynamic model?, world packed
Arrays = tuple[Array, Array, Array, Array, float, bool, Array, Array]


@kernel
def _model_row(c: Array, row: int, xu: Array) -> float:
    """Row `row` of [Ad Bd] [x; u], summed in the order of the numpy einsum it replaced (two
    lanes, even and odd terms, added last)."""
    a = ABD + 5 * row
    even = (c[a] * xu[0] + c[a + 2] * xu[2]) + c[a + 4] * xu[4]
    return even + (c[a + 1] * xu[1] + c[a + 3] * xu[3])


@kernel
def _drive(
    x: Array, c: Array, right: float, left: float, dt: float, dynamic: bool
) -> tuple[float, float]:
    """Apply the saturated command to the model (x, c: one episode's rows); return the mean
    speed and the turn over the period."""
    xu = x[XU : XU + 5]
    xu[3] = min(max(right, -c[U_MAX]), c[U_MAX])
    xu[4] = min(max(left, -c[U_MAX]), c[U_MAX])
    if dynamic:
        v, omega, theta = _model_row(c, 0, xu), _model_row(c, 1, xu), _model_row(c, 2, xu)
        v_mean, turn = 0.5 * (xu[0] + v), theta - xu[2]
        xu[0], xu[1], xu[2] = v, omega, theta
    else:
        r = c[WHEEL_RADIUS]
        v_mean = 0.5 * r * (xu[3] + xu[4])
        turn = 0.5 * r / c[HALF_TRACK] * (xu[3] - xu[4]) * dt
        xu[0], xu[1], xu[2] = v_mean, turn / dt, xu[2] + turn
    return v_mean, turn


@kernel
def _move(x: Array, v_mean: float, turn: float, dt: float) -> None:
    """Exact arc for constant speed and turn rate over the step: chord = v dt sinc(turn/2)."""
    half = 0.5 * turn
    sinc = math.sin(half) / half if half != 0 else 1.0
    chord = v_mean * dt * sinc
    heading = x[POSE + 2] + half
    x[POSE] += chord * math.cos(heading)
    x[POSE + 1] += chord * math.sin(heading)
    x[POSE + 2] = x[XU + 2] = wrap(x[XU + 2])


@kernel
def _odometry(x: Array, c: Array, v_mean: float, turn: float, dt: float) -> None:
    """Encoder counts from the wheel rotation, then the odometry equations (notes 9.3)."""
    along = v_mean * dt
    x[WHEELS] += (along + turn * c[HALF_TRACK]) * c[PER_WHEEL_RADIUS]
    x[WHEELS + 1] += (along + turn * -c[HALF_TRACK]) * c[PER_WHEEL_RADIUS]
    right = math.floor(x[WHEELS] * c[COUNTS_PER_RAD])
    left = math.floor(x[WHEELS + 1] * c[COUNTS_PER_RAD])
    d_right, d_left = right - x[COUNTS], left - x[COUNTS + 1]
    x[COUNTS], x[COUNTS + 1] = right, left
    forward = (d_right + d_left) * c[COUNT_FORWARD]
    rotation = (d_right - d_left) * c[COUNT_TURN]
    x[ODOM + 2] = wrap(x[ODOM + 2] + rotation)
    x[ODOM] += forward * math.cos(x[ODOM + 2])
    x[ODOM + 1] += forward * math.sin(x[ODOM + 2])
    x[MEASURED] = c[FILTER_KEEP] * x[MEASURED] + c[FILTER_GAIN] * forward
    x[MEASURED + 1] = c[FILTER_KEEP] * x[MEASURED + 1] + c[FILTER_GAIN] * rotation


@kernel
def scan(state: Array, consts: Array, t: float, values: Array, index: Array) -> None:
    """Scan the world (World.packed) at time t from every episode's true pose, and note the
    goal's position."""
    w = unpack(values, index)
    k = state.shape[1] - RANGES
    cos, sin = np.empty((state.shape[0], k)), np.empty((state.shape[0], k))
    for b in range(state.shape[0]):  # the rays turned by the heading
        heading_cos, heading_sin = math.cos(state[b, POSE + 2]), math.sin(state[b, POSE + 2])
        for j in range(k):
            ray_cos, ray_sin = consts[b, IR_COS + j], consts[b, IR_COS + k + j]
            cos[b, j] = heading_cos * ray_cos - heading_sin * ray_sin
            sin[b, j] = heading_sin * ray_cos + heading_cos * ray_sin
    origin, max_range, reach = state[:, POSE : POSE + 2], consts[:, MAX_RANGE], consts[:, REACH]
    scan_world(w, t, origin, cos, sin, max_range, reach, state[:, RANGES:], state[:, CLEARANCE])
    goal_x, goal_y = goal_position(w, t)
    state[:, GOAL], state[:, GOAL + 1] = goal_x, goal_y


@kernel
def act(
    state: Array,
    consts: Array,
    command: Array,
    dt: float,
    dynamic: bool,
    t: float,
    values: Array,
    index: Array,
) -> None:
    """One period of every episode under `command` (B, 2), then the scan at the new time t."""
    for b in range(state.shape[0]):
        x, c = state[b], consts[b]
        v_mean, turn = _drive(x, c, command[b, 0], command[b, 1], dt, dynamic)
        _move(x, v_mean, turn, dt)
        _odometry(x, c, v_mean, turn, dt)
    scan(state, consts, t, values, index)


@kernel
def sense(
    state: Array,
    consts: Array,
    seeds: Array,
    step: int,
    t: float,
    times: Array,
    pose: Array,
    velocity: Array,
    ir: Array,
    goal: Array,
) -> None:
    """Fill the observation at time t of step `step`: times (B,), odometry pose (B, 3),
    velocity (B, 2), IR readings (B, K) (scan minus footprint, plus noise, clipped), goal."""
    k = ir.shape[1]
    for b in range(state.shape[0]):
        x, c = state[b], consts[b]
        times[b] = t
        pose[b] = x[ODOM : ODOM + 3]
        velocity[b] = x[MEASURED : MEASURED + 2]
        key = noise.key(seeds[b], step)
        for j in range(k):
            reading = x[RANGES + j] - c[FOOT]
            if c[NOISE_STD] > 0:
                reading += c[NOISE_STD] * noise.gaussian(key, j, k)
            ir[b, j] = min(max(reading, c[IR_LOW]), c[IR_HIGH])
        goal[b] = x[GOAL : GOAL + 2]


@kernel
def truth(state: Array, consts: Array, pose: Array, clearance: Array, collided: Array) -> None:
    """Fill the true pose (B, 3), the footprint's clearance (B,) and whether it collides."""
    for b in range(state.shape[0]):
        pose[b] = state[b, POSE : POSE + 3]
        clearance[b] = state[b, CLEARANCE] - consts[b, FOOT]
        collided[b] = clearance[b] < 0


@kernel
def sense_step(
    arrays: Arrays, times: Array, pose: Array, velocity: Array, ir: Array, goal: Array
) -> None:
    """`sense` at the robot's clock."""
    state, consts, seeds, clock = arrays[0], arrays[1], arrays[2], arrays[3]
    sense(state, consts, seeds, int(clock[STEP]), clock[T], times, pose, velocity, ir, goal)


@kernel
def act_step(arrays: Arrays, command: Array) -> None:
    """Advance the clock by one period and `act` under `command` (B, 2)."""
    state, consts, _, clock, dt, dynamic, values, index = arrays
    clock[T], clock[STEP] = clock[T] + dt, clock[STEP] + 1
    act(state, consts, command, dt, dynamic, clock[T], values, index)


@kernel
def truth_step(arrays: Arrays, pose: Array, collided: Array, clearance: Array) -> None:
    """`truth`."""
    truth(arrays[0], arrays[1], pose, clearance, collided)
