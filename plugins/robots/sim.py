"""Simulated differential-drive robot: dynamic or kinematic model, IR sensors, encoders, odometry.

Dynamic model (paper-notes 5.2): x = [v, omega, theta], u = [u_r, u_l] wheel torques,
y = [v, theta], discretised exactly (zero-order hold, in closed form: the speed and turning
channels are decoupled first-order lags); the position follows the exact arc of the step's mean
speed.  Kinematic model: commands are wheel speeds.  Planners and controllers see only the
encoder odometry; the true pose is kept for metrics.  Each period runs as one compiled call
per method for the whole batch (sim_kernels.py).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import model_validator

from fapf_core import noise
from fapf_core.interfaces import (
    Command,
    Compiled,
    Context,
    Observation,
    Robot,
    RobotSpec,
    Truth,
    ray_groups,
)
from fapf_core.params import Directions, Params, param
from fapf_core.world import World

from . import sim_kernels as kernels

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
    ir_angles: Directions = param(IR_ANGLES, unit="rad", description="sensor directions")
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


#: Taylor terms of the lag integrals below SMALL_RATE * dt, where the closed forms cancel
SMALL_RATE, TERMS = 0.05, 10
SIGNS = np.array([1.0, -1.0])  # right/left wheel: forward plus/minus turning


def lag_integrals(rate: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For x' = -rate x + u over one step: e^(-rate dt), phi = int_0^dt e^(-rate s) ds and
    psi = int_0^dt phi(s) ds (the integral of x when x is an angle rate), each (B,).

    phi = dt (1 - e^-z) / z and psi = dt^2 (z - 1 + e^-z) / z^2 with z = rate dt; for small z
    (no friction: z = 0) their Taylor series, sum_k (-z)^k / (k+1)! and / (k+2)!, avoid 0/0.
    """
    z = rate * dt
    small = z < SMALL_RATE
    safe = np.where(small, 1.0, z)
    powers = (-z[:, None]) ** np.arange(TERMS)
    factorials = np.cumprod(np.arange(1.0, TERMS + 3))  # 1!, 2!, ...
    # row sums, not a matrix product: BLAS's order of addition changes with the batch size
    phi = np.where(small, np.sum(powers / factorials[:TERMS], axis=1), -np.expm1(-safe) / safe)
    psi = np.where(
        small,
        np.sum(powers / factorials[1 : TERMS + 1], axis=1),
        (safe + np.expm1(-safe)) / safe**2,
    )
    return np.exp(-z), dt * phi, dt * dt * psi


def discretise(p: Any, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation (Ad (B,3,3), Bd (B,3,2)) of the linear model.

    M v' = -2c/r^2 v + (u_r + u_l)/r and J w' = -2c b^2/r^2 w + b (u_r - u_l)/r, with the wheel
    inertia added to M and J as seen at the body; theta' = w.  Both channels are first-order
    lags, so the matrix exponential has the closed form of lag_integrals.
    """
    mass = p.mass + p.payload_mass
    inertia = p.inertia + p.payload_mass * p.payload_radius**2
    r, b, c, iw = p.wheel_radius, p.half_track, p.friction, p.wheel_inertia
    mv, mw = mass * r**2 + 2 * iw, inertia * r**2 + 2 * b**2 * iw
    decay_v, phi_v, _ = lag_integrals(2 * c / mv, dt)
    decay_w, phi_w, psi_w = lag_integrals(2 * c * b**2 / mw, dt)
    ad = np.zeros((len(mass), 3, 3))
    ad[:, 0, 0], ad[:, 1, 1], ad[:, 2, 1], ad[:, 2, 2] = decay_v, decay_w, phi_w, 1.0
    bd = np.zeros((len(mass), 3, 2))
    bd[:, 0] = (r / mv * phi_v)[:, None]
    bd[:, 1] = (r * b / mw * phi_w)[:, None] * SIGNS
    bd[:, 2] = (r * b / mw * psi_w)[:, None] * SIGNS
    return ad, bd


def accel_max(p: Any) -> np.ndarray:
    """Linear acceleration (or braking) with both wheels at full torque, (B,) m/s^2."""
    mass = p.mass + p.payload_mass
    return 2 * p.tau_max * p.wheel_radius / (mass * p.wheel_radius**2 + 2 * p.wheel_inertia)


class SimRobot(Robot):
    """Differential drive with IR sensors, encoders and odometry, in a simulated world.

    The world is scanned once per step, after moving: the same pass gives the IR ranges that
    the next sense() returns and the clearance that truth() reports.  Each episode's state and
    constants are rows of two blocks that the compiled kernels of sim_kernels advance; `pose`,
    `state` (v, omega, theta), `applied`, `counts`, `odom` and `measured` are views of them.
    """

    name = "sim"
    summary = "Simulated differential drive: dynamic/kinematic model, 5 IR rays, encoders, odometry"
    Params = SimParams

    def reset(self, scenario: Any, dt: float) -> Context:
        p, n = self.p, self.batch
        self.model = str(p.model[0])
        if set(p.model.tolist()) != {self.model}:
            raise ValueError("sim: all episodes of one batch need the same 'model'")
        self.world, self.dt = World.from_scenario(scenario), dt
        self.clock = np.zeros(2)  # t, periods: advanced by the act kernel
        self.ir_angles = p.ir_angles.astype(float)
        self.ir_angles.flags.writeable = False  # shared by every observation
        self.ir_groups = ray_groups(self.ir_angles)
        self.x = np.zeros((n, kernels.RANGES + self.ir_angles.shape[1]))
        self.pose, self.odom = self._columns(kernels.POSE, 3), self._columns(kernels.ODOM, 3)
        self.state, self.applied = self._columns(kernels.XU, 3), self._columns(kernels.XU + 3, 2)
        self.counts = self._columns(kernels.COUNTS, 2)
        self.measured = self._columns(kernels.MEASURED, 2)
        self.pose[:] = self.odom[:] = np.asarray(scenario.start.pose, float)
        self.state[:, 2] = self.pose[:, 2]
        self.spec = RobotSpec(
            p.tau_max,
            p.v_max,
            p.wheel_radius,
            p.half_track,
            p.footprint_radius,
            "torque" if self.model == "dynamic" else "wheel_speed",
            accel_max(p),
        )
        self.consts = self._constants(p)
        kernels.scan(self.x, self.consts, 0.0, *self.world.packed)
        self.arrays: kernels.Arrays = (
            *(self.x, self.consts, self.seeds, self.clock, dt),
            *(self.model == "dynamic", *self.world.packed),
        )
        return Context(world=self.world, spec=self.spec, dt=dt, batch=n)

    @property
    def t(self) -> float:
        """Time since reset, s."""
        return float(self.clock[kernels.T])

    @property
    def step(self) -> int:
        """Control periods since reset."""
        return int(self.clock[kernels.STEP])

    def compiled(self) -> Compiled:
        return Compiled((kernels.sense_step, kernels.act_step, kernels.truth_step), self.arrays)

    def _columns(self, start: int, width: int) -> np.ndarray:
        """A view of `width` columns of the state block from `start`."""
        return self.x[:, start : start + width]

    def _constants(self, p: Any) -> np.ndarray:
        """Per-episode constants of the step, (B, C) in the column order of sim_kernels."""
        limit = p.tau_max if self.model == "dynamic" else p.v_max / p.wheel_radius
        metres_per_count = 2 * np.pi * p.wheel_radius * p.odometry_scale / p.encoder_cpr
        max_range = p.ir_range + p.footprint_radius  # from the centre
        ad, bd = discretise(p, self.dt)
        return np.column_stack(
            (
                limit,
                p.footprint_radius,
                p.ir_min,
                p.ir_range,
                p.ir_noise_std,
                max_range,
                max_range + noise.MAX_GAUSSIAN * p.ir_noise_std + 1e-9,  # reach
                p.wheel_radius,
                p.half_track,
                p.encoder_cpr / (2 * np.pi),  # counts per wheel radian
                1 / p.wheel_radius,
                metres_per_count / 2,  # counts (right + left) -> forward motion
                metres_per_count / (2 * p.half_track),  # counts (right - left) -> turn
                p.velocity_filter,
                (1 - p.velocity_filter) / self.dt,
                np.concatenate((ad, bd), axis=2).reshape(self.batch, 15),  # [Ad Bd]
                np.cos(self.ir_angles),
                np.sin(self.ir_angles),
            )
        )

    def sense(self) -> Observation:
        n, rays = self.batch, self.ir_angles.shape[1]
        obs = Observation(
            np.empty(n),
            np.empty((n, 3)),
            np.empty((n, 2)),
            np.empty((n, rays)),
            self.ir_angles,
            self.p.ir_range,
            np.empty((n, 2)),
            self.ir_groups,
        )
        kernels.sense_step(self.arrays, obs.t, obs.pose, obs.velocity, obs.ir, obs.goal)
        return obs

    def act(self, command: Command) -> None:
        if command.kind != self.spec.accepts:
            raise ValueError(
                f"sim ({self.model} model) needs {self.spec.accepts} commands, got {command.kind}"
            )
        values = np.asarray(command.values, dtype=float)
        if values.shape != (self.batch, 2):
            raise ValueError(f"sim: command values must be ({self.batch}, 2), got {values.shape}")
        kernels.act_step(self.arrays, values)

    def truth(self) -> Truth:
        n = self.batch
        truth = Truth(np.empty((n, 3)), np.empty(n, dtype=bool), np.empty(n))
        kernels.truth_step(self.arrays, truth.pose, truth.collided, truth.clearance)
        return truth
