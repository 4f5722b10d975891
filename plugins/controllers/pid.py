"""Two PID motion controllers, velocity and azimuth, mixed into right/left wheel commands.

u_v = PID(v_ref - v), u_theta = PID(wrap(theta_ref - theta)); u_r = u_v + u_theta,
u_l = u_v - u_theta, saturated at the robot's torque limit with the forward (braking) part
first.  Anti-windup: an integrator stops while the output is saturated in its direction.

A period of the whole batch is one compiled call: gains and robot limits are packed per episode
at reset, the integrators and previous errors kept in one state array.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from fapf_core.interfaces import Command, Compiled, Context, Controller, Observation, Reference
from fapf_core.jit import kernel, wrap
from fapf_core.mathutil import clip, saturate_forward_first
from fapf_core.params import Params, param

Array = np.ndarray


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
        self.torque = kinds.pop() == "torque"
        self.dt = ctx.dt
        p, spec = self.p, ctx.spec
        columns = (
            *(p.kp_velocity, p.kp_azimuth, p.ki_velocity, p.ki_azimuth),
            *(p.kd_velocity, p.kd_azimuth, p.integral_limit),
            *(spec.tau_max, spec.v_max, spec.wheel_radius, spec.half_track),
        )
        self.episodes = np.stack([np.broadcast_to(c, (self.batch,)) for c in columns], axis=1)
        self.state = np.zeros((self.batch, 5))

    def control(self, ref: Reference, obs: Observation) -> Command:
        out = np.empty((self.batch, 2))
        args = (ref.v, ref.theta, obs.velocity, obs.pose, out)
        _control(self.episodes, self.state, self.dt, self.torque, *args)
        return Command(out, "torque" if self.torque else "wheel_speed")

    def compiled(self, obs: Observation) -> Compiled:
        return Compiled((pid_step,), (self.episodes, self.state, self.dt, self.torque))


@kernel
def pid_step(
    arrays: tuple[Array, Array, float, bool],
    v_ref: Array,
    theta_ref: Array,
    t: Array,
    pose: Array,
    velocity: Array,
    ir: Array,
    goal: Array,
    command: Array,
) -> None:
    """_control in the calling convention of the loop's compiled path (Controller.compiled)."""
    episodes, state, dt, torque = arrays
    _control(episodes, state, dt, torque, v_ref, theta_ref, velocity, pose, command)


@kernel
def _control(
    episodes: Array,
    state: Array,
    dt: float,
    torque: bool,
    v_ref: Array,
    theta_ref: Array,
    velocity: Array,
    pose: Array,
    out: Array,
) -> None:
    """One period of every episode: commands into out (B, 2), state updated.

    episodes (B, 11): kp, ki, kd (velocity, azimuth each), the integral bound, tau_max, v_max,
    wheel radius, half track; state (B, 5): integrals and previous errors (velocity, azimuth),
    1 once there is a previous error (the derivative is 0 before).
    """
    for b in range(len(out)):
        gain, integral, previous = episodes[b], state[b, 0:2], state[b, 2:4]
        e_v, e_t = v_ref[b] - velocity[b, 0], wrap(theta_ref[b] - pose[b, 2])
        d_v = d_t = 0.0
        if state[b, 4]:
            d_v, d_t = (e_v - previous[0]) / dt, wrap(e_t - previous[1]) / dt
        previous[0], previous[1], state[b, 4] = e_v, e_t, 1.0
        trial_v, trial_t = integral[0] + e_v * dt, integral[1] + e_t * dt
        u_v = gain[0] * e_v + gain[2] * trial_v + gain[4] * d_v
        u_t = gain[1] * e_t + gain[3] * trial_t + gain[5] * d_t
        if torque:
            forward, turn = saturate_forward_first(u_v, u_t, gain[7])
            # the largest wheel-torque cut, max |(u_v - forward) +- (u_t - turn)|
            saturated = abs(u_v - forward) + abs(u_t - turn) > 1e-12
            # anti-windup: an integrator stops while the output is saturated in its direction
            # (error * u > 0; where the error is 0 the integrator does not move anyway)
            keep_v, keep_t = saturated and e_v * u_v > 0, saturated and e_t * u_t > 0
            out[b, 0], out[b, 1] = forward + turn, forward - turn
        else:
            limit, v = gain[8] / gain[9], v_ref[b] + u_v
            right, left = (v + gain[10] * u_t) / gain[9], (v - gain[10] * u_t) / gain[9]
            keep_v = keep_t = abs(right) > limit or abs(left) > limit
            out[b, 0], out[b, 1] = clip(right, -limit, limit), clip(left, -limit, limit)
        bound = gain[6]
        integral[0] = clip(integral[0] if keep_v else trial_v, -bound, bound)
        integral[1] = clip(integral[1] if keep_t else trial_t, -bound, bound)
