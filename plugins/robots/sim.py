"""Simulated differential-drive robot: dynamic or kinematic model, IR sensors, encoders, odometry.

Dynamic model (paper-notes 5.2): x = [v, omega, theta], u = [u_r, u_l] wheel torques,
y = [v, theta], discretised exactly (zero-order hold, matrix exponential); the position follows
the exact arc of the step's mean speed.  Kinematic model: commands are wheel speeds.  Planners
and controllers see only the encoder odometry; the true pose is kept for metrics.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import model_validator
from scipy.linalg import expm

from fapf_core import noise
from fapf_core.interfaces import Command, Context, Observation, Robot, RobotSpec, Truth
from fapf_core.mathutil import wrap
from fapf_core.params import Params, param
from fapf_core.world import World

#: The two parameter sets of paper-notes 5.3; both are assumptions, not the paper's Table 1.
PRESETS: dict[str, dict[str, float]] = {
    "deng": dict(
        mass=10.0,
        inertia=1.0,
        wheel_radius=0.3,
        half_track=0.25,
        tau_max=1.87,
        v_max=0.5,
        footprint_radius=0.3,
    ),
    "rover5": dict(
        mass=1.8,
        inertia=0.015,
        wheel_radius=0.03,
        half_track=0.095,
        tau_max=0.98,
        v_max=0.28,
        footprint_radius=0.16,
    ),
}
IR_ANGLES = (0.0, -np.pi / 4, -np.pi / 2, np.pi / 4, np.pi / 2)  # S1 front, S2/S3 right, S4/S5 left


class SimParams(Params):
    preset: Literal["deng", "rover5"] = param("deng", description="fills unset body parameters")
    model: Literal["dynamic", "kinematic"] = param("dynamic", description="torque or speed input")
    mass: float = param(10.0, lo=0.1, hi=500, unit="kg", description="body mass M")
    inertia: float = param(1.0, lo=1e-4, hi=100, unit="kg m^2", description="yaw inertia J")
    wheel_radius: float = param(0.3, lo=0.005, hi=1, unit="m", description="wheel radius r")
    half_track: float = param(0.25, lo=0.01, hi=1, unit="m", description="half wheel distance b")
    tau_max: float = param(1.87, lo=0.01, hi=100, unit="N m", description="wheel torque limit")
    v_max: float = param(0.5, lo=0.01, hi=10, unit="m/s", description="maximum speed")
    footprint_radius: float = param(0.3, lo=0.01, hi=2, unit="m", description="collision circle")
    wheel_inertia: float = param(0.0, lo=0, hi=1, unit="kg m^2", description="I_w per wheel")
    friction: float = param(0.0, lo=0, hi=10, unit="N m s", description="viscous friction c")
    payload_mass: float = param(0.0, lo=0, hi=200, unit="kg", description="added load")
    payload_radius: float = param(0.15, lo=0, hi=1, unit="m", description="load gyration radius")
    ir_angles: tuple[float, ...] = param(IR_ANGLES, unit="rad", description="sensor directions")
    ir_range: float = param(2.0, lo=0.1, hi=10, unit="m", description="IR maximum range")
    ir_min: float = param(0.05, lo=0, hi=1, unit="m", description="IR minimum range")
    ir_noise_std: float = param(0.0, lo=0, hi=1, unit="m", description="IR Gaussian noise")
    encoder_cpr: float = param(1000 / 3, lo=1, hi=1e6, unit="1/rev", description="counts/rev")
    odometry_scale: float = param(1.0, lo=0.5, hi=1.5, description="nominal/true wheel radius")
    velocity_filter: float = param(0.5, lo=0, hi=0.99, description="low-pass on v, omega")

    @model_validator(mode="before")
    @classmethod
    def _fill_from_preset(cls, data: Any) -> Any:
        if isinstance(data, dict):
            data = {**PRESETS.get(data.get("preset", "deng"), {}), **data}
        return data


def discretise(p: Any, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation (Ad (B,3,3), Bd (B,3,2)) of the linear model."""
    mass = p.mass + p.payload_mass
    inertia = p.inertia + p.payload_mass * p.payload_radius**2
    r, b, c, iw = p.wheel_radius, p.half_track, p.friction, p.wheel_inertia
    mv, mw = mass * r**2 + 2 * iw, inertia * r**2 + 2 * b**2 * iw
    ad, bd = [], []
    for k in range(len(mass)):
        m = np.zeros((5, 5))
        m[0, 0], m[1, 1], m[2, 1] = -2 * c[k] / mv[k], -2 * c[k] * b[k] ** 2 / mw[k], 1.0
        m[0, 3:] = r[k] / mv[k]
        m[1, 3:] = np.array([1, -1]) * r[k] * b[k] / mw[k]
        e = expm(m * dt)
        ad.append(e[:3, :3])
        bd.append(e[:3, 3:])
    return np.array(ad), np.array(bd)


class SimRobot(Robot):
    """Differential drive with IR sensors, encoders and odometry, in a simulated world."""

    name = "sim"
    summary = "Simulated differential drive: dynamic/kinematic model, 5 IR rays, encoders, odometry"
    Params = SimParams

    def reset(self, scenario: Any, dt: float) -> Context:
        p, n = self.p, self.batch
        self.model = str(p.model[0])
        if set(p.model.tolist()) != {self.model}:
            raise ValueError("sim: all episodes of one batch need the same 'model'")
        self.world, self.dt, self.t, self.step = World.from_scenario(scenario), dt, 0.0, 0
        self.ad, self.bd = discretise(p, dt)
        self.pose = np.tile(np.asarray(scenario.start.pose, float), (n, 1))
        self.state = np.zeros((n, 3))  # v, omega, theta
        self.state[:, 2] = self.pose[:, 2]
        self.wheel_angle = np.zeros((n, 2))
        self.counts = np.zeros((n, 2))
        self.odom = self.pose.copy()
        self.measured = np.zeros((n, 2))
        self.applied = np.zeros((n, 2))
        self.spec = RobotSpec(
            p.tau_max,
            p.v_max,
            p.wheel_radius,
            p.half_track,
            p.footprint_radius,
            "torque" if self.model == "dynamic" else "wheel_speed",
        )
        return Context(world=self.world, spec=self.spec, dt=dt, batch=n)

    def sense(self) -> Observation:
        p = self.p
        angles = self.pose[:, 2:3] + p.ir_angles
        ranges = self.world.raycast(self.pose[:, :2], angles, self.t) - p.footprint_radius[:, None]
        if np.any(p.ir_noise_std > 0):
            ranges = ranges + p.ir_noise_std[:, None] * noise.gaussian(
                self.seeds, self.step, angles.shape[1]
            )
        ranges = np.clip(ranges, p.ir_min[:, None], p.ir_range[:, None])
        goal = np.broadcast_to(self.world.goal_at(self.t), (self.batch, 2))
        return Observation(
            np.full(self.batch, self.t),
            self.odom.copy(),
            self.measured.copy(),
            ranges,
            np.broadcast_to(p.ir_angles, ranges.shape),
            p.ir_range,
            goal,
        )

    def act(self, command: Command) -> None:
        if command.kind != self.spec.accepts:
            raise ValueError(
                f"sim ({self.model} model) needs {self.spec.accepts} commands, got {command.kind}"
            )
        p = self.p
        if self.model == "dynamic":
            u = np.clip(command.values, -p.tau_max[:, None], p.tau_max[:, None])
            old = self.state
            self.state = (self.ad @ old[:, :, None] + self.bd @ u[:, :, None])[:, :, 0]
            v_mean = 0.5 * (old[:, 0] + self.state[:, 0])
            turn = self.state[:, 2] - old[:, 2]
        else:
            limit = (p.v_max / p.wheel_radius)[:, None]
            u = np.clip(command.values, -limit, limit)
            v_mean = 0.5 * p.wheel_radius * (u[:, 0] + u[:, 1])
            turn = 0.5 * p.wheel_radius / p.half_track * (u[:, 0] - u[:, 1]) * self.dt
            self.state = np.stack((v_mean, turn / self.dt, self.state[:, 2] + turn), axis=1)
        self.applied = u
        self._move(v_mean, turn)
        self._odometry(v_mean, turn)
        self.t, self.step = self.t + self.dt, self.step + 1

    def _move(self, v_mean: np.ndarray, turn: np.ndarray) -> None:
        """Exact arc for constant speed and turn rate over the step."""
        mid = self.pose[:, 2] + 0.5 * turn
        chord = v_mean * self.dt * np.sinc(turn / (2 * np.pi))
        self.pose[:, 0] += chord * np.cos(mid)
        self.pose[:, 1] += chord * np.sin(mid)
        self.pose[:, 2] = wrap(self.state[:, 2])
        self.state[:, 2] = self.pose[:, 2]

    def _odometry(self, v_mean: np.ndarray, turn: np.ndarray) -> None:
        """Encoder counts from the wheel rotation, then the odometry equations (notes 9.3)."""
        p = self.p
        along = v_mean * self.dt
        self.wheel_angle += (
            np.stack((along + p.half_track * turn, along - p.half_track * turn), axis=1)
            / p.wheel_radius[:, None]
        )
        counts = np.floor(self.wheel_angle * (p.encoder_cpr / (2 * np.pi))[:, None])
        dn, self.counts = counts - self.counts, counts
        metres = dn * (2 * np.pi * p.wheel_radius * p.odometry_scale / p.encoder_cpr)[:, None]
        du = metres.mean(axis=1)
        dtheta = (metres[:, 0] - metres[:, 1]) / (2 * p.half_track)
        self.odom[:, 2] = wrap(self.odom[:, 2] + dtheta)
        self.odom[:, 0] += du * np.cos(self.odom[:, 2])
        self.odom[:, 1] += du * np.sin(self.odom[:, 2])
        a = p.velocity_filter[:, None]
        self.measured = a * self.measured + (1 - a) * np.stack((du, dtheta), axis=1) / self.dt

    def truth(self) -> Truth:
        clear = self.world.clearance(self.pose[:, :2], self.t) - self.p.footprint_radius
        return Truth(self.pose.copy(), clear < 0, clear)
