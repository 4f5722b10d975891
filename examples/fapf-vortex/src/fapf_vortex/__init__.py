"""Vortex potential field planner: repulsion turned 45 degrees so the robot circulates."""

from __future__ import annotations

import numpy as np

from fapf_core import Context, Observation, Params, Planner, Reference, param
from fapf_core.hookspecs import hookimpl


class VortexParams(Params):
    zeta: float = param(
        2.0, lo=0.05, hi=10.0, unit="1/s^2", tunable=True, description="attractive gain"
    )
    eta: float = param(
        0.3, lo=0.01, hi=10.0, unit="m^3/s^2", tunable=True, description="repulsive gain"
    )
    d0: float = param(1.5, lo=0.1, hi=5.0, unit="m", description="obstacle influence distance")
    d_star: float = param(2.0, lo=0.1, hi=20.0, unit="m", description="conic attraction beyond")


class VortexField(Planner):
    """Conic attraction plus Khatib repulsion turned 45 degrees towards the goal's side."""

    name = "vortex"
    summary = (
        "Vortex APF: repulsion turned towards the goal side so the robot circulates round obstacles"
    )
    Params = VortexParams

    def reset(self, ctx: Context) -> None:
        self.v_max = ctx.spec.v_max

    def plan(self, obs: Observation) -> Reference:
        p = self.p
        to_goal = obs.goal - obs.pose[:, :2]
        d_goal = np.maximum(np.hypot(to_goal[:, 0], to_goal[:, 1]), 1e-9)
        force = to_goal / d_goal[:, None] * (p.zeta * np.minimum(d_goal, p.d_star))[:, None]
        angles = obs.pose[:, 2:3] + obs.ir_angles
        d = np.maximum(obs.ir, 0.02)
        active = (obs.ir < obs.ir_max[:, None]) & (d < p.d0[:, None])
        push = np.where(active, p.eta[:, None] * (1 / d - 1 / p.d0[:, None]) / d**2, 0.0)
        away = -np.stack((np.cos(angles), np.sin(angles)), axis=2)
        cross = to_goal[:, None, 0] * away[..., 1] - to_goal[:, None, 1] * away[..., 0]
        side = np.where(cross >= 0, -1.0, 1.0)[..., None]  # rotate towards the goal's side
        rotated = np.stack((-away[..., 1], away[..., 0]), axis=2) * side
        swirl = (away + rotated) / np.sqrt(2.0)  # half away, half around
        force = force + np.einsum("bk,bkd->bd", push, swirl)
        theta = np.arctan2(force[:, 1], force[:, 0])
        heading = np.cos(np.angle(np.exp(1j * (theta - obs.pose[:, 2]))))
        speed = np.minimum(self.v_max, np.hypot(force[:, 0], force[:, 1])) * np.maximum(heading, 0)
        return Reference(speed, theta)


@hookimpl
def fapf_planners() -> list[type]:
    return [VortexField]
