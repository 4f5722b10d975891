"""Sliding-mode speed and heading controller: an example third-party fapf controller.

Two sliding surfaces per episode, from the reference (v_ref, theta_ref) and the odometry::

    s_v     = v_ref - v                                  (speed error)
    s_theta = lam * wrap(theta_ref - theta) - omega      (heading error less the turn rate)

On s_theta = 0 the heading error decays as exp(-lam t).  Each channel pushes towards its
surface with the robot's full torque, u = tau_max sat(s / phi): proportional inside a boundary
layer of width phi, which removes the chattering of a pure sign law (Slotine & Li, Applied
Nonlinear Control, 1991, ch. 7).  Wheels: right u_v + u_theta, left u_v - u_theta, turning
served first so that neither wheel exceeds tau_max.
"""

from __future__ import annotations

import numpy as np

from fapf_core import Command, Context, Controller, FapfError, Observation, Params, Reference, param
from fapf_core.hookspecs import hookimpl


class SlidingModeParams(Params):
    lam: float = param(
        2.0, lo=0.1, hi=20.0, unit="1/s", tunable=True, description="heading surface slope"
    )
    phi_v: float = param(
        0.2, lo=0.01, hi=2.0, unit="m/s", tunable=True, description="speed boundary layer"
    )
    phi_theta: float = param(
        1.0, lo=0.01, hi=10.0, unit="rad/s", tunable=True, description="heading boundary layer"
    )
    authority: float = param(
        1.0, lo=0.1, hi=1.0, description="share of the robot's torque limit the controller uses"
    )


class SlidingMode(Controller):
    """Speed and heading sliding-mode control with boundary layers, in wheel torques."""

    name = "smc"
    summary = "Sliding-mode speed and heading control with boundary layers, in wheel torques"
    Params = SlidingModeParams

    def reset(self, ctx: Context) -> None:
        if ctx.spec.accepts != "torque":
            raise FapfError(
                f"smc sends wheel torques; this robot accepts {ctx.spec.accepts} commands "
                "(the sim takes torques with robot.model=dynamic)"
            )
        self.tau = self.p.authority * ctx.spec.tau_max  # (B,): each episode its own limit

    def control(self, ref: Reference, obs: Observation) -> Command:
        p = self.p  # every field is a (B,) array: one value per episode
        heading_error = np.angle(np.exp(1j * (ref.theta - obs.pose[:, 2])))  # wrapped
        s_v = ref.v - obs.velocity[:, 0]
        s_theta = p.lam * heading_error - obs.velocity[:, 1]
        turn = self.tau * np.clip(s_theta / p.phi_theta, -1.0, 1.0)
        room = self.tau - np.abs(turn)  # what turning leaves for the speed
        forward = np.clip(self.tau * s_v / p.phi_v, -room, room)
        return Command(np.stack((forward + turn, forward - turn), axis=1), "torque")


@hookimpl
def fapf_controllers() -> list[type]:
    from .compiled import CompiledSlidingMode  # it subclasses SlidingMode, defined above

    return [SlidingMode, CompiledSlidingMode]
