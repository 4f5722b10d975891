"""The closed loop: sense -> plan -> control -> act at a fixed period, for B episodes at once.

An episode ends when the robot's true position is within the goal tolerance ("goal"), its
footprint touches an obstacle ("collision"), it leaves the world bounds ("out_of_bounds"),
it has made no headway for `stall_time` ("stall": the local-minimum case, see
fapf_core.stall), or at the scenario's time limit ("timeout").
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .interfaces import BatchPlugin, Controller, Planner, Robot
from .metrics import MetricsAccumulator
from .scenario import Scenario
from .stall import StallDetector

Array = np.ndarray
REASONS = ("goal", "collision", "out_of_bounds", "stall", "timeout")
#: column names of the multi-column trajectory arrays
COLUMNS = {
    "pose": ("x", "y", "theta"),
    "odom": ("x_odom", "y_odom", "theta_odom"),
    "velocity": ("v", "omega"),
    "command": ("u_right", "u_left"),
    "goal": ("goal_x", "goal_y"),
}


@dataclass(frozen=True)
class LoopSettings:
    """How the loop runs and when it gives up; the defaults suit the paper's scenarios."""

    dt: float = 0.05  # s, control period
    stall_time: float = 20.0  # s without progress
    stall_progress: float = 0.25  # m of goal-distance improvement that counts as headway
    stall_radius: float = 1.0  # m moved from the last headway point that counts as headway
    record: bool = True  # keep the per-step trajectory
    max_time: float | None = None  # s; end every episode by then (None: the scenario's limit)


@dataclass
class EpisodeResult:
    """Metrics (B,) per episode and, when recorded, the trajectory as (T, B, ...) arrays."""

    scenario: Scenario
    metrics: dict[str, Array]
    end_step: Array  # (B,) number of control periods each episode ran
    robot_radius: Array  # (B,) footprint, for drawing
    trajectory: dict[str, Array] = field(default_factory=dict)
    robot_log: Any = None  # the robot's episode_log(), e.g. serial frames of a physical trial

    @property
    def batch(self) -> int:
        return len(self.end_step)

    def metrics_frame(self) -> pd.DataFrame:
        """One row per episode."""
        frame = pd.DataFrame({k: np.asarray(v) for k, v in self.metrics.items()})
        frame.insert(0, "episode", np.arange(self.batch))
        return frame

    def trajectory_frame(self) -> pd.DataFrame:
        """Long format: one row per (episode, step), only the steps each episode ran."""
        if not self.trajectory:
            raise ValueError("the episode was run with record=False")
        steps = len(self.trajectory["t"])
        columns: dict[str, Array] = {
            "episode": np.repeat(np.arange(self.batch)[None, :], steps, axis=0),
            "step": np.repeat(np.arange(steps)[:, None], self.batch, axis=1),
        }
        for key, value in self.trajectory.items():
            if value.ndim == 2:
                columns[key] = value
            else:
                names = COLUMNS.get(key, [f"{key}_{j}" for j in range(value.shape[2])])
                for j, name in enumerate(names):
                    columns[name] = value[:, :, j]
        keep = columns["step"] < self.end_step[None, :]
        frame = pd.DataFrame({k: np.asarray(v)[keep] for k, v in columns.items()})
        return frame.sort_values(["episode", "step"], kind="stable").reset_index(drop=True)


def _check_batch(plugins: list[BatchPlugin]) -> int:
    sizes = {p.name: p.batch for p in plugins}
    if len(set(sizes.values())) != 1:
        raise ValueError(f"all plugins need the same batch size, got {sizes}")
    return plugins[0].batch


class _Endings:
    """Why and after how many periods each episode ended; ended episodes keep stepping."""

    def __init__(self, batch: int) -> None:
        self.reason = np.full(batch, "", dtype=object)
        self.end_step = np.zeros(batch, dtype=int)
        self.odom_error = np.zeros(batch)
        self.running = np.ones(batch, dtype=bool)

    def end(self, ended: Array, step: int, hits: list[tuple[str, Array]], error: Array) -> None:
        """Episodes `ended` (B,) stop after `step` periods, each for the first (reason, flags)
        of `hits` that holds for it; `error` (B, 2) is the odometry position error at the start
        of their last period."""
        unset = ended.copy()
        for name, hit in hits:
            mark = unset & hit
            self.reason[mark] = name
            unset &= ~mark
        self.end_step[ended] = step
        self.odom_error[ended] = np.hypot(error[ended, 0], error[ended, 1])
        self.running &= ~ended


def run_episode(
    scenario: Scenario,
    robot: Robot,
    planner: Planner,
    controller: Controller,
    settings: LoopSettings | None = None,
) -> EpisodeResult:
    """Run B episodes of `scenario` in lockstep and return their metrics and trajectories."""
    s = settings or LoopSettings()
    batch = _check_batch([robot, planner, controller])
    ctx = robot.reset(scenario, s.dt)
    planner.reset(ctx)
    controller.reset(ctx)
    world, tolerance = ctx.world, scenario.goal.tolerance
    truth = robot.truth()
    if truth.collided.any():
        first = int(np.argmax(truth.collided))
        warnings.warn(
            f"{scenario.name}: {int(truth.collided.sum())} of {batch} episodes start in contact "
            f"with an obstacle (episode {first}: clearance {truth.clearance[first]:.3f} m, "
            f"footprint radius {ctx.spec.radius[first]:.3f} m); they end at once as collisions",
            stacklevel=2,
        )
    metrics = MetricsAccumulator(truth, world.goal_at(0.0))
    endings = _Endings(batch)
    stall = StallDetector(
        truth.pose[:, :2],
        np.linalg.norm(truth.pose[:, :2] - world.goal_at(0.0), axis=1),
        s.stall_progress,
        s.stall_radius,
        s.stall_time,
    )
    lo, hi = world.bounds[:2], world.bounds[2:]
    record: dict[str, list[Array]] = {}
    limit = scenario.time_limit if s.max_time is None else min(scenario.time_limit, s.max_time)
    steps = max(1, int(round(limit / s.dt)))
    for k in range(steps):
        obs = robot.sense()
        ref = planner.plan(obs)
        cmd = controller.control(ref, obs)
        if s.record:
            _append(record, obs, ref, cmd.values, truth)
        before = truth  # the true state this step started from
        robot.act(cmd)
        truth = robot.truth()
        metrics.update(obs, ref, truth)
        t = (k + 1) * s.dt
        position = truth.pose[:, :2]
        to_goal = position - world.goal_at(t)
        d_goal = np.hypot(to_goal[:, 0], to_goal[:, 1])
        goal, collision = d_goal <= tolerance, truth.collided
        outside = ((position < lo) | (position > hi)).any(axis=1)
        stalled = stall.update(t, position, d_goal)
        ended = (goal | collision | outside | stalled) & endings.running
        if ended.any():
            hits = list(zip(REASONS, (goal, collision, outside, stalled), strict=False))
            endings.end(ended, k + 1, hits, obs.pose[:, :2] - before.pose[:, :2])
            metrics.freeze(ended)
            if not endings.running.any():
                break
    running = endings.running.copy()
    endings.end(running, k + 1, [("timeout", running)], obs.pose[:, :2] - before.pose[:, :2])
    metrics.freeze(running)
    result = metrics.finish(endings.reason.astype(str), endings.end_step, s.dt, endings.odom_error)
    trajectory = {key: np.asarray(v) for key, v in record.items()}
    return EpisodeResult(
        scenario, result, endings.end_step, ctx.spec.radius, trajectory, robot.episode_log()
    )


def _append(record: dict[str, list[Array]], obs: Any, ref: Any, command: Array, truth: Any) -> None:
    """Store one step: the state the step started from and what was decided in it."""
    rows = {
        "t": obs.t,
        "pose": truth.pose,
        "odom": obs.pose,
        "velocity": obs.velocity,
        "v_ref": ref.v,
        "theta_ref": ref.theta,
        "command": command,
        "ir": obs.ir,
        "goal": obs.goal,
        "clearance": truth.clearance,
        **{f"ref_{key}": value for key, value in ref.extras.items()},
    }
    for key, value in rows.items():
        record.setdefault(key, []).append(np.array(value, dtype=float))
