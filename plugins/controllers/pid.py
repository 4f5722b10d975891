"""Two PID motion controllers, velocity and azimuth, mixed into right/left wheel commands.

u_v = PID(v_ref - v), u_theta = PID(wrap(theta_ref - theta)); u_r = u_v + u_theta,
u_l = u_v - u_theta, saturated at the robot's torque limit with the forward (braking) part
first.  Anti-windup: an integrator stops while the output is saturated in its direction.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from fapf_core.interfaces import Command, Context, Controller, Observation, Reference
from fapf_core.mathutil import body_to_wheels, mix, saturate_forward_first, wrap
from fapf_core.params import Params, param


class PIDParams(Params):
    kp_velocity: float = param(
        6.0,
        lo=0.0,
        hi=50.0,
        unit="N m s/m",
        tunable=True,
        description="velocity PID proportional gain",
    )
    ki_velocity: float = param(
        0.5, lo=0.0, hi=20.0, unit="N m/m", tunable=True, description="velocity PID integral gain"
    )
    kd_velocity: float = param(
        0.2,
        lo=0.0,
        hi=10.0,
        unit="N m s^2/m",
        tunable=True,
        description="velocity PID derivative gain",
    )
    kp_azimuth: float = param(
        2.0,
        lo=0.0,
        hi=50.0,
        unit="N m/rad",
        tunable=True,
        description="azimuth PID proportional gain",
    )
    ki_azimuth: float = param(
        0.1,
        lo=0.0,
        hi=20.0,
        unit="N m/(rad s)",
        tunable=True,
        description="azimuth PID integral gain",
    )
    kd_azimuth: float = param(
        3.0,
        lo=0.0,
        hi=10.0,
        unit="N m s/rad",
        tunable=True,
        description="azimuth PID derivative gain",
    )
    integral_limit: float = param(
        2.0, lo=0.0, hi=100.0, unit="error s", description="bound on each integrator state"
    )
    output: Literal["torque", "wheel_speed"] = param(
        "torque", description="command kind: wheel torques (dynamic model) or wheel speeds"
    )


class PIDController(Controller):
    """Velocity and azimuth PID controllers with anti-windup and saturation."""

    name = "pid"
    summary = "Two PIDs (velocity, azimuth) with anti-windup, mixed into saturated wheel commands"
    Params = PIDParams

    def reset(self, ctx: Context) -> None:
        kinds = set(self.p.output.tolist())
        if len(kinds) != 1:
            raise ValueError("pid: all episodes of one batch need the same 'output' kind")
        self.kind = kinds.pop()
        self.ctx = ctx
        self.dt = ctx.dt
        self.integral = np.zeros((self.batch, 2))
        self.previous: np.ndarray | None = None
        p = self.p
        self.kp = np.stack((p.kp_velocity, p.kp_azimuth), axis=1)
        self.ki = np.stack((p.ki_velocity, p.ki_azimuth), axis=1)
        self.kd = np.stack((p.kd_velocity, p.kd_azimuth), axis=1)
        self.bound = p.integral_limit[:, None]

    def control(self, ref: Reference, obs: Observation) -> Command:
        error = np.empty((self.batch, 2))
        np.subtract(ref.v, obs.velocity[:, 0], out=error[:, 0])
        error[:, 1] = wrap(ref.theta - obs.pose[:, 2])
        if self.previous is None:
            d_error = np.zeros_like(error)
        else:
            d_error = error - self.previous
            d_error[:, 1] = wrap(d_error[:, 1])
            d_error /= self.dt
        self.previous = error
        trial = self.integral + error * self.dt
        u = self.kp * error + self.ki * trial + self.kd * d_error
        if self.kind == "torque":
            return self._torques(u, error, trial)
        return self._speeds(ref, u, trial)

    def _torques(self, u: np.ndarray, error: np.ndarray, trial: np.ndarray) -> Command:
        forward, turn = saturate_forward_first(u[:, 0], u[:, 1], self.ctx.spec.tau_max)
        # the largest wheel-torque cut, max |(u_v - forward) +- (u_theta - turn)|
        saturated = np.abs(u[:, 0] - forward) + np.abs(u[:, 1] - turn) > 1e-12
        # anti-windup: an integrator stops while the output is saturated in its direction
        # (error * u > 0; where the error is 0 the integrator does not move anyway)
        frozen = saturated[:, None] & (error * u > 0)
        self._integrate(np.where(frozen, self.integral, trial))
        return Command(mix(forward, turn), "torque")

    def _speeds(self, ref: Reference, u: np.ndarray, trial: np.ndarray) -> Command:
        spec = self.ctx.spec
        wheels = body_to_wheels(ref.v + u[:, 0], u[:, 1], spec.wheel_radius, spec.half_track)
        limit = (spec.v_max / spec.wheel_radius)[:, None]
        frozen = (np.abs(wheels) > limit).any(axis=1, keepdims=True)
        self._integrate(np.where(frozen, self.integral, trial))
        return Command(np.minimum(np.maximum(wheels, -limit), limit), "wheel_speed")

    def _integrate(self, value: np.ndarray) -> None:
        self.integral = np.minimum(np.maximum(value, -self.bound), self.bound)
