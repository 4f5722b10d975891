"""Artificial potential field planners: classical (Khatib) and modified (Ge-Cui, conic attraction).

Both turn the net force into a reference: theta = atan2(F), v = min(v_max, k_v |F|), slowed by
cos(heading error) so that the robot turns before it drives.  Obstacle knowledge comes from the
IR readings (unknown environment, the paper's setting) or, when asked, from the scenario's map.

A period of the whole batch is one compiled call (`apf_episode` per episode): the parameters
are packed at reset into one (B, P) array, and the sums over the obstacle points keep the order
of the numpy code they replaced (`dot`, `total`), so that the results are the same bit for bit.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import numpy as np

from fapf_core.interfaces import Compiled, Context, Observation, Planner, Reference, ray_groups
from fapf_core.jit import inline, kernel
from fapf_core.params import Params, param

Array = np.ndarray
Inputs = tuple[Array, Array, Array, Array, Array, Array, Array, Array]  # PotentialField.inputs
MIN_DISTANCE = 0.02  # m; repulsion is evaluated no closer than this
# columns of the packed parameters (B, P); ACCEL_MAX is NaN where the deceleration is unknown
(ZETA, ETA, D0, SPEED_GAIN, NEAREST, BRAKE_FRACTION, STOP_DISTANCE) = range(7)
(MODIFIED, N, D_STAR, V_MAX, ACCEL_MAX, RADIUS, USE_MAP, COLUMNS) = range(7, 15)
# rows of a period's output (R, B): the reference, its extras, the braking limit inside it
V, THETA, FORCE, OBSTACLES, BRAKE, ROWS = range(6)
# rows of the obstacle points: distance, unit vector robot -> point, repulsion away, goal-wards
DISTANCE, TOWARDS_X, TOWARDS_Y, AWAY, GOALWARD, POINT_ROWS = range(6)
# rows of the observation's ray groups (interfaces.ray_groups)
FRONT, RIGHT, LEFT, FORWARD = range(4)


class APFParams(Params):
    zeta: float = param(
        2.0, lo=0.05, hi=10.0, unit="1/s^2", tunable=True, description="attractive gain zeta"
    )
    eta: float = param(
        0.3, lo=0.01, hi=10.0, unit="m^3/s^2", tunable=True, description="repulsive gain eta"
    )
    d0: float = param(1.5, lo=0.1, hi=5.0, unit="m", description="obstacle influence distance")
    speed_gain: float = param(
        1.0, lo=0.01, hi=10.0, unit="s", description="k_v: reference speed per unit of net force"
    )
    knowledge: Literal["sensors", "map"] = param(
        "sensors", description="obstacles from the IR readings, or from the scenario map"
    )
    aggregate: Literal["sum", "nearest"] = param(
        "sum", description="repulsion summed over sensed points, or from the nearest only"
    )
    brake_fraction: float = param(
        0.5,
        lo=0.0,
        hi=1.0,
        description="plan to stop in front of obstacles using this share of the robot's "
        "full-torque deceleration (0: no braking limit)",
    )
    stop_distance: float = param(
        0.05, lo=0.0, hi=1.0, unit="m", description="clearance left when braking to a stop"
    )


class ModifiedAPFParams(APFParams):
    n: float = param(2.0, lo=0.5, hi=4.0, description="goal-distance exponent of the repulsion")
    d_star: float = param(
        2.0,
        lo=0.1,
        hi=20.0,
        unit="m",
        description="d*_goal: quadratic attraction inside, conic outside",
    )


class PotentialField(Planner):
    """Shared loop of both APF planners; subclasses choose attraction and repulsion."""

    modified: ClassVar[bool]  # Ge-Cui repulsion and conic attraction, else Khatib's

    def reset(self, ctx: Context) -> None:
        self.ctx = ctx
        if set(self.p.knowledge.tolist()) != {self.p.knowledge[0]}:
            raise ValueError(f"{self.name}: all episodes of one batch need the same 'knowledge'")
        self.use_map = self.p.knowledge[0] == "map"
        self.config = packed(self.columns())
        self._no_map = (np.zeros((self.batch, 0)), np.zeros((self.batch, 0, 2)))
        self._layout_angles: Array | None = None

    def columns(self) -> list[Array | float]:
        """The per-episode parameters, in the order of the COLUMNS constants."""
        p, spec = self.p, self.ctx.spec
        accel = math.nan if spec.accel_max is None else spec.accel_max
        n, d_star = (p.n, p.d_star) if self.modified else (0.0, 0.0)
        return [
            *(p.zeta, p.eta, p.d0, p.speed_gain, p.aggregate == "nearest"),
            *(p.brake_fraction, p.stop_distance, float(self.modified), n, d_star),
            *(spec.v_max, accel, spec.radius, float(self.use_map)),
        ]

    def plan(self, obs: Observation) -> Reference:
        return self.apf_reference(obs)[0]

    def apf_reference(self, obs: Observation) -> tuple[Reference, Array]:
        """The APF reference and the braking limit inside it (for layers built on the APF)."""
        out = np.empty((ROWS, len(obs.ir)))
        apf_kernel(self.config, *self.inputs(obs), out)
        extras = {"force": out[FORCE], "obstacles": out[OBSTACLES]}
        return Reference(out[V], out[THETA], extras), out[BRAKE]

    def compiled(self, obs: Observation) -> Compiled | None:
        if self.use_map:  # the map's nearest obstacles are found in Python each period
            return None
        out = np.empty((ROWS, len(obs.ir)))
        return Compiled((apf_step,), (self.config, *self.inputs(obs)[3:], out))

    def inputs(self, obs: Observation) -> Inputs:
        """What the kernels read of an observation: pose, goal, IR readings, sensor layout
        (3, B, K: angles, their cos and sin), range, ray groups, and the map's obstacles
        (distances (B, G) and nearest points (B, G, 2); none when sensing)."""
        if obs.ir_groups is None:
            obs.ir_groups = ray_groups(obs.ir_angles)  # as Observation's properties keep it
        if self.use_map:
            obstacles = self.ctx.world.nearest_obstacles(obs.pose[:, :2], float(obs.t[0]))
        else:
            obstacles = self._no_map
        layout = self._sensor_layout(obs.ir_angles)
        return (obs.pose, obs.goal, obs.ir, layout, obs.ir_max, obs.ir_groups, *obstacles)

    def _sensor_layout(self, angles: Array) -> Array:
        """The sensor directions relative to the heading, their cos and sin (3, B, K).

        Reused while the robot hands over the same read-only array that owns its data (the
        sim does: a fixed layout per episode); recomputed for any other array.
        """
        fixed = not angles.flags.writeable and angles.base is None
        if not fixed or angles is not self._layout_angles:
            self._layout = np.stack((angles, np.cos(angles), np.sin(angles))).astype(float)
            self._layout_angles = angles
        return self._layout


class ClassicalAPF(PotentialField):
    """Khatib repulsion and quadratic attraction: the baseline with the classical local minima."""

    name = "apf"
    summary = "Classical APF: Khatib repulsion, quadratic attraction (the paper's APF-PID baseline)"
    Params = APFParams
    modified = False


class ModifiedAPF(PotentialField):
    """Ge-Cui repulsion scaled by d_goal^n (the goal is the global minimum), conic attraction."""

    name = "mapf"
    summary = "Modified APF: Ge-Cui goal-distance repulsion, thresholded conic/quadratic attraction"
    Params = ModifiedAPFParams
    modified = True


def packed(columns: list[Array | float]) -> Array:
    """Per-episode values (B,) or shared numbers as the columns of one (B, P) float array."""
    rows = max(np.size(c) for c in columns)
    return np.column_stack([np.broadcast_to(np.asarray(c, float), (rows,)) for c in columns])


@kernel
def apf_kernel(
    config: Array,
    pose: Array,
    goal: Array,
    ir: Array,
    layout: Array,
    ir_max: Array,
    groups: Array,
    dist: Array,
    near: Array,
    out: Array,
) -> None:
    """One period of the APF planner for the batch: reference rows (ROWS, B) into out."""
    points = obstacle_points(config, pose, ir, layout, ir_max, dist, near)
    for b in range(len(ir)):
        v, theta, force, count, brake = apf_episode(b, config, pose, goal, ir, groups, points)
        out[V, b], out[THETA, b], out[FORCE, b] = v, theta, force
        out[OBSTACLES, b], out[BRAKE, b] = count, brake


@kernel
def apf_step(
    arrays: tuple[Array, Array, Array, Array, Array, Array, Array],
    t: Array,
    pose: Array,
    velocity: Array,
    ir: Array,
    goal: Array,
    v: Array,
    theta: Array,
) -> None:
    """apf_kernel in the calling convention of the loop's compiled path (Planner.compiled)."""
    config, layout, ir_max, groups, dist, near, out = arrays
    apf_kernel(config, pose, goal, ir, layout, ir_max, groups, dist, near, out)
    v[:], theta[:] = out[V], out[THETA]


@inline
def obstacle_points(
    config: Array, pose: Array, ir: Array, layout: Array, ir_max: Array, dist: Array, near: Array
) -> Array:
    """The obstacle points of every episode (B, POINT_ROWS, K): the IR readings (inf where
    nothing is seen) or the map's obstacles, as distance from the robot's surface and unit
    vector robot -> point; rows for their repulsion."""
    if config[0, USE_MAP]:  # the same for the whole batch
        points = np.empty((len(ir), POINT_ROWS, dist.shape[1]))
        for b in range(len(ir)):
            mapped(b, config[b], pose, dist, near, points[b])
    else:
        points = np.empty((len(ir), POINT_ROWS, ir.shape[1]))
        for b in range(len(ir)):
            sensed(b, pose, ir, layout, ir_max, points[b])
    return points


@inline
def apf_episode(
    b: int, config: Array, pose: Array, goal: Array, ir: Array, groups: Array, points: Array
) -> tuple[float, float, float, int, float]:
    """Episode b's APF reference: speed, heading, |F|, obstacle points in use, braking limit."""
    c, heading = config[b], pose[b, 2]
    to_x, to_y = goal[b, 0] - pose[b, 0], goal[b, 1] - pose[b, 1]
    d_goal = np.maximum(math.hypot(to_x, to_y), 1e-9)
    count = repulsion(c, d_goal, points[b])
    # attraction and the goal-ward repulsion share the unit vector to_goal / d_goal
    pull = (attraction(c, d_goal) + total(points[b, GOALWARD])) / d_goal
    force_x = pull * to_x - dot(points[b, AWAY], points[b, TOWARDS_X])
    force_y = pull * to_y - dot(points[b, AWAY], points[b, TOWARDS_Y])
    theta = math.atan2(force_y, force_x)
    magnitude = math.hypot(force_x, force_y)
    speed = np.minimum(c[V_MAX], c[SPEED_GAIN] * magnitude)
    speed *= np.maximum(math.cos(theta - heading), 0.0)  # cos needs no angle wrap
    brake = braking_speed(c, nearest(ir[b], groups[FORWARD, b]))
    return np.minimum(speed, brake), theta, magnitude, count, brake


@inline
def sensed(b: int, pose: Array, ir: Array, layout: Array, ir_max: Array, points: Array) -> None:
    """Episode b's IR readings as obstacle points (inf: nothing seen)."""
    heading = pose[b, 2]
    cos, sin = math.cos(heading), math.sin(heading)
    for k in range(ir.shape[1]):
        points[DISTANCE, k] = ir[b, k] if ir[b, k] < ir_max[b] else math.inf
        ray_x, ray_y = layout[1, b, k], layout[2, b, k]
        points[TOWARDS_X, k] = cos * ray_x - sin * ray_y
        points[TOWARDS_Y, k] = sin * ray_x + cos * ray_y


@inline
def mapped(b: int, c: Array, pose: Array, dist: Array, near: Array, points: Array) -> None:
    """Episode b's map obstacles as obstacle points, distances from the robot's surface."""
    for k in range(dist.shape[1]):
        dx, dy = near[b, k, 0] - pose[b, 0], near[b, k, 1] - pose[b, 1]
        norm = np.maximum(math.hypot(dx, dy), 1e-12)
        points[DISTANCE, k] = dist[b, k] - c[RADIUS]
        points[TOWARDS_X, k], points[TOWARDS_Y, k] = dx / norm, dy / norm


@inline
def repulsion(c: Array, d_goal: float, points: Array) -> int:
    """Repulsive magnitudes of the points within d0 (all of them, or the nearest only
    for 'nearest' episodes): away from each, and towards the goal; 0 for the others.
    Khatib's, or Ge-Cui's scaled by d_goal^n; how many points repel."""
    d0, eta, exponent = c[D0], c[ETA], c[N]
    n, closest = points.shape[1], math.inf
    for k in range(n):
        closest = np.minimum(closest, points[DISTANCE, k])
    goal_factor = d_goal ** (exponent - 1.0) if c[MODIFIED] else 0.0
    count = 0
    for k in range(n):
        distance = points[DISTANCE, k]
        points[AWAY, k] = points[GOALWARD, k] = 0.0
        if distance < d0 and (not c[NEAREST] or distance == closest):
            count += 1
            d = np.maximum(distance, MIN_DISTANCE)
            gap = 1 / d - 1 / d0
            push = eta * gap
            if c[MODIFIED]:
                points[AWAY, k] = push * (goal_factor * d_goal) / (d * d)
                points[GOALWARD, k] = 0.5 * exponent * push * gap * goal_factor
            else:
                points[AWAY, k] = push / (d * d)
    return count


@inline
def attraction(c: Array, d_goal: float) -> float:
    """Magnitude of the attractive force: quadratic potential, or conic beyond d*_goal."""
    return c[ZETA] * (np.minimum(d_goal, c[D_STAR]) if c[MODIFIED] else d_goal)


@inline
def braking_speed(c: Array, forward: float) -> float:
    """The speed from which the robot can still stop short of what its forward rays see:
    v = sqrt(2 f a (d - stop_distance)), a the full-torque deceleration, f brake_fraction.
    Our addition [RECON]: without it a heavy robot (the paper's 50 kg load) overruns."""
    if math.isnan(c[ACCEL_MAX]) or not c[BRAKE_FRACTION] > 0:
        return math.inf
    room = np.maximum(forward - c[STOP_DISTANCE], 0.0)
    return math.sqrt(2.0 * c[BRAKE_FRACTION] * c[ACCEL_MAX] * room)


@inline
def nearest(ir: Array, group: Array) -> float:
    """The nearest reading of a ray group (Observation.front, ...): inf where it has no ray."""
    out = math.inf
    for k in range(len(ir)):
        if group[k]:
            out = np.minimum(out, ir[k])
    return out


@inline
def total(values: Array) -> float:
    """sum(values) in np.add.reduce's order: left to right below 8 values, else numpy's
    pairwise blocks (eight running sums, added as a tree, then the rest)."""
    n, out = len(values), 0.0
    if n < 8:
        for k in range(n):
            out += values[k]
        return out
    r0, r1, r2, r3 = values[0], values[1], values[2], values[3]
    r4, r5, r6, r7 = values[4], values[5], values[6], values[7]
    k = 8
    while k <= n - 8:  # scalars, not an array: an allocation here slows every call
        r0, r1, r2, r3 = r0 + values[k], r1 + values[k + 1], r2 + values[k + 2], r3 + values[k + 3]
        r4, r5 = r4 + values[k + 4], r5 + values[k + 5]
        r6, r7 = r6 + values[k + 6], r7 + values[k + 7]
        k += 8
    out = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for j in range(k, n):
        out += values[j]
    return 0.0 + out


@inline
def dot(a: Array, b: Array) -> float:
    """sum(a * b) in np.einsum's order ("bk,bk->b", two-lane vectors): even and odd terms in
    two sums, eight terms at a time (each eight added from the last), then a pair at a time;
    the two sums added."""
    n, even, odd, k = len(a), 0.0, 0.0, 0
    while k <= n - 8:
        for j in range(6, -1, -2):
            even = a[k + j] * b[k + j] + even
            odd = a[k + j + 1] * b[k + j + 1] + odd
        k += 8
    while k < n:
        even = a[k] * b[k] + even
        odd = (a[k + 1] * b[k + 1] if k + 1 < n else 0.0) + odd
        k += 2
    return 0.0 + (even + odd)
