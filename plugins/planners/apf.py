"""Artificial potential field planners: classical (Khatib) and modified (Ge-Cui, conic attraction).

Both turn the net force into a reference: theta = atan2(F), v = min(v_max, k_v |F|), slowed by
cos(heading error) so that the robot turns before it drives.  Obstacle knowledge comes from the
IR readings (unknown environment, the paper's setting) or, when asked, from the scenario's map.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from fapf_core.interfaces import Context, Observation, Planner, Reference
from fapf_core.mathutil import rotate
from fapf_core.params import Params, param

Array = np.ndarray
MIN_DISTANCE = 0.02  # m; repulsion is evaluated no closer than this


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
    """Shared loop of both APF planners; subclasses define attraction and repulsion."""

    def reset(self, ctx: Context) -> None:
        self.ctx = ctx
        if set(self.p.knowledge.tolist()) != {self.p.knowledge[0]}:
            raise ValueError(f"{self.name}: all episodes of one batch need the same 'knowledge'")
        self.use_map = self.p.knowledge[0] == "map"
        nearest = self.p.aggregate == "nearest"
        self.nearest_only = nearest[:, None] if nearest.any() else None
        self.d0 = self.p.d0[:, None]
        self._layout_angles: Array | None = None

    def plan(self, obs: Observation) -> Reference:
        return self.apf_reference(obs)[0]

    def apf_reference(self, obs: Observation) -> tuple[Reference, Array]:
        """The APF reference and the braking limit inside it (for layers built on the APF)."""
        to_goal = obs.goal - obs.pose[:, :2]
        d_goal = np.maximum(np.hypot(to_goal[:, 0], to_goal[:, 1]), 1e-9)
        d_obs, towards_x, towards_y = self._obstacles(obs)  # (B, K) each
        keep = self._influential(d_obs)
        f_away, f_goal = self.repulsion(np.maximum(d_obs, MIN_DISTANCE), self.d0, d_goal[:, None])
        f_away, f_goal = np.where(keep, f_away, 0.0), np.where(keep, f_goal, 0.0)
        # attraction and the goal-ward repulsion share the unit vector to_goal / d_goal
        pull = (self.attraction(d_goal) + np.add.reduce(f_goal, axis=1)) / d_goal
        force_x = pull * to_goal[:, 0] - np.einsum("bk,bk->b", f_away, towards_x)
        force_y = pull * to_goal[:, 1] - np.einsum("bk,bk->b", f_away, towards_y)
        theta = np.arctan2(force_y, force_x)
        magnitude = np.hypot(force_x, force_y)
        speed = np.minimum(self.ctx.spec.v_max, self.p.speed_gain * magnitude)
        speed *= np.maximum(np.cos(theta - obs.pose[:, 2]), 0.0)  # cos needs no angle wrap
        brake = self.braking_speed(obs)
        speed = np.minimum(speed, brake)
        obstacles = np.add.reduce(keep, axis=1, dtype=int)
        return Reference(speed, theta, {"force": magnitude, "obstacles": obstacles}), brake

    def braking_speed(self, obs: Observation) -> Array:
        """The speed from which the robot can still stop short of what its forward rays see:
        v = sqrt(2 f a (d - stop_distance)), a the full-torque deceleration, f brake_fraction.
        Our addition [RECON]: without it a heavy robot (the paper's 50 kg load) overruns."""
        a = self.ctx.spec.accel_max
        if a is None:
            return np.full(len(obs.ir), np.inf)
        room = np.maximum(obs.forward - self.p.stop_distance, 0.0)
        limit = np.sqrt(2.0 * self.p.brake_fraction * a * room)
        return np.where(self.p.brake_fraction > 0, limit, np.inf)

    def _obstacles(self, obs: Observation) -> tuple[Array, Array, Array]:
        """Distances robot surface -> obstacle (B, K) and unit vectors robot -> obstacle (x, y)."""
        if self.use_map:
            dist, nearest = self.ctx.world.nearest_obstacles(obs.pose[:, :2], float(obs.t[0]))
            dx, dy = nearest[..., 0] - obs.pose[:, :1], nearest[..., 1] - obs.pose[:, 1:2]
            norm = np.maximum(np.hypot(dx, dy), 1e-12)
            return dist - self.ctx.spec.radius[:, None], dx / norm, dy / norm
        towards_x, towards_y = rotate(*self._sensor_layout(obs.ir_angles), obs.pose[:, 2])
        return np.where(obs.ir < obs.ir_max[:, None], obs.ir, np.inf), towards_x, towards_y

    def _sensor_layout(self, angles: Array) -> tuple[Array, Array]:
        """cos and sin (B, K) of the sensor directions relative to the heading.

        Reused while the robot hands over the same read-only array that owns its data (the
        sim does: a fixed layout per episode); recomputed for any other array.
        """
        fixed = not angles.flags.writeable and angles.base is None
        if not fixed or angles is not self._layout_angles:
            self._layout, self._layout_angles = (np.cos(angles), np.sin(angles)), angles
        return self._layout

    def _influential(self, d_obs: Array) -> Array:
        """Obstacle points within d0 (B, K): all of them, or the nearest for 'nearest' episodes."""
        near = d_obs < self.d0
        if self.nearest_only is not None:
            near &= ~self.nearest_only | (d_obs == d_obs.min(axis=1, keepdims=True))
        return near

    def attraction(self, d_goal: Array) -> Array:
        """Magnitude of the attractive force towards the goal, (B,)."""
        raise NotImplementedError

    def repulsion(self, d: Array, d0: Array, d_goal: Array) -> tuple[Array, Array]:
        """Repulsive magnitudes (B, K): away from each obstacle point, and towards the goal."""
        raise NotImplementedError


class ClassicalAPF(PotentialField):
    """Khatib repulsion and quadratic attraction: the baseline with the classical local minima."""

    name = "apf"
    summary = "Classical APF: Khatib repulsion, quadratic attraction (the paper's APF-PID baseline)"
    Params = APFParams

    def attraction(self, d_goal: Array) -> Array:
        return self.p.zeta * d_goal

    def repulsion(self, d: Array, d0: Array, d_goal: Array) -> tuple[Array, Array]:
        away = self.p.eta[:, None] * (1 / d - 1 / d0) / d**2
        return away, np.zeros_like(away)


class ModifiedAPF(PotentialField):
    """Ge-Cui repulsion scaled by d_goal^n (the goal is the global minimum), conic attraction."""

    name = "mapf"
    summary = "Modified APF: Ge-Cui goal-distance repulsion, thresholded conic/quadratic attraction"
    Params = ModifiedAPFParams

    def attraction(self, d_goal: Array) -> Array:
        return self.p.zeta * np.minimum(d_goal, self.p.d_star)

    def repulsion(self, d: Array, d0: Array, d_goal: Array) -> tuple[Array, Array]:
        eta, n = self.p.eta[:, None], self.p.n[:, None]
        gap = 1 / d - 1 / d0
        push = eta * gap
        goal_factor = d_goal ** (n - 1)
        return push * (goal_factor * d_goal) / (d * d), (0.5 * n) * push * gap * goal_factor
