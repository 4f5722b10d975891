"""The closed loop: sense -> plan -> control -> act at a fixed period, for B episodes at once.

An episode ends when the robot's true position is within the goal tolerance ("goal"), its
footprint touches an obstacle ("collision"), it leaves the world bounds ("out_of_bounds"),
it has made no headway for `stall_time` ("stall": the local-minimum case, see
fapf_core.stall), when a planner's reference or a controller's command is not finite
("invalid", with a warning: a NaN would otherwise run on as a NaN pose), or at the scenario's
time limit ("timeout").

A period's bookkeeping of the whole batch (metrics, stall detection, endings) is one compiled
call; an episode that ended keeps its values while the batch steps on without it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from . import metrics, stall
from .interfaces import BatchPlugin, Controller, Observation, Planner, Reference, Robot, Truth
from .jit import kernel
from .scenario import Scenario

Array = np.ndarray
REASONS = ("goal", "collision", "out_of_bounds", "stall", "timeout", "invalid")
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


#: rows of the loop's own state, after the metrics' and the stall detector's: why each episode
#: ended (0 while it runs, else 1 + its index in REASONS), after how many periods, and its
#: odometry position error (x, y) at the start of its last period
REASON, END_STEP, ERROR_X, ERROR_Y = range(4)
STALL = metrics.ROWS  # first row of the stall detector's state
ENDS = STALL + stall.ROWS  # first row of the loop's own
ROWS = ENDS + 4
GOAL, COLLISION, OUTSIDE, STALLED, TIMEOUT, INVALID = range(1, 7)  # 1 + index in REASONS


@kernel
def _bookkeeping(
    state: Array,
    limits: Array,
    step: int,
    t: float,
    goal: Array,
    pose: Array,
    collided: Array,
    clearance: Array,
    odometry: Array,
    velocity: Array,
    ref_v: Array,
    ref_theta: Array,
    command: Array,
) -> int:
    """One period's metrics, stall detection and endings for every episode still running: the
    true state at its end (`pose`, `collided`, `clearance`, at time t after `step` periods),
    what was sensed (`odometry`, `velocity`), aimed for (`ref_*`) and commanded in it.
    `limits` holds goal tolerance, bounds (x_lo, y_lo, x_hi, y_hi), stall progress, radius
    and window.
    Returns how many episodes still run."""
    acc, headway, ends = state[:STALL], state[STALL:ENDS], state[ENDS:]
    tolerance, x_lo, y_lo, x_hi, y_hi = limits[0], limits[1], limits[2], limits[3], limits[4]
    progress, radius, window = limits[5], limits[6], limits[7]
    running = 0
    for b in range(state.shape[1]):
        if ends[REASON, b] != 0.0:
            continue
        ends[ERROR_X, b] = odometry[b, 0] - acc[metrics.X, b]
        ends[ERROR_Y, b] = odometry[b, 1] - acc[metrics.Y, b]
        finite = math.isfinite(ref_v[b]) and math.isfinite(ref_theta[b])
        if not (finite and math.isfinite(command[b, 0]) and math.isfinite(command[b, 1])):
            ends[REASON, b], ends[END_STEP, b] = INVALID, step - 1  # this period did not count
            continue
        metrics.accumulate(acc, b, pose, collided, clearance, odometry, velocity, ref_v, ref_theta)
        x, y = pose[b, 0], pose[b, 1]
        d_goal = math.hypot(x - goal[0], y - goal[1])
        stuck = stall.stalled(headway, b, t, x, y, d_goal, progress, radius, window)
        if d_goal <= tolerance:
            ends[REASON, b] = GOAL
        elif collided[b]:
            ends[REASON, b] = COLLISION
        elif x < x_lo or y < y_lo or x > x_hi or y > y_hi:
            ends[REASON, b] = OUTSIDE
        elif stuck:
            ends[REASON, b] = STALLED
        else:
            running += 1
            continue
        ends[END_STEP, b] = step
    return running


class _Recorder:
    """The per-step trajectory, written into (T, B, ...) arrays allocated at the first step."""

    def __init__(self, steps: int) -> None:
        self.steps = steps
        self.arrays: dict[str, Array] = {}

    def add(self, k: int, obs: Observation, ref: Reference, command: Array, truth: Truth) -> None:
        """Store step k: the state it started from and what was decided in it."""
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
            column = self.arrays.get(key)
            if column is None:  # NaN before the step it first appears in (a late diagnostic)
                column = self.arrays[key] = np.full((self.steps, *np.shape(value)), np.nan)
            column[k] = value

    def trajectory(self, steps: int) -> dict[str, Array]:
        """The first `steps` steps of every array."""
        return {key: value[:steps] for key, value in self.arrays.items()}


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
    goal, position = world.goal_at(0.0), truth.pose[:, :2]
    state = np.zeros((ROWS, batch))
    state[:STALL] = metrics.start(truth, goal)
    state[STALL:ENDS] = stall.start(position, np.linalg.norm(position - goal, axis=1))
    limits = np.array(
        [tolerance, *world.bounds[:4], s.stall_progress, s.stall_radius, s.stall_time], float
    )
    limit = scenario.time_limit if s.max_time is None else min(scenario.time_limit, s.max_time)
    steps = max(1, int(round(limit / s.dt)))
    recorder = _Recorder(steps) if s.record else None
    dt, goal_at = s.dt, world.goal_at
    for k in range(steps):
        obs = robot.sense()
        ref = planner.plan(obs)
        cmd = controller.control(ref, obs)
        if recorder is not None:
            recorder.add(k, obs, ref, cmd.values, truth)
        robot.act(cmd)
        truth = robot.truth()
        t = (k + 1) * dt
        running = _bookkeeping(
            state,
            limits,
            k + 1,
            t,
            goal_at(t),
            truth.pose,
            truth.collided,
            truth.clearance,
            obs.pose,
            obs.velocity,
            ref.v,
            ref.theta,
            cmd.values,
        )
        if not running:
            break
    ends = state[ENDS:]
    timeout = ends[REASON] == 0
    ends[REASON, timeout], ends[END_STEP, timeout] = TIMEOUT, k + 1
    reason = np.array(REASONS, dtype=object)[ends[REASON].astype(int) - 1].astype(str)
    end_step = ends[END_STEP].astype(int)
    if np.any(reason == "invalid"):
        first = int(np.argmax(reason == "invalid"))
        warnings.warn(
            f"{scenario.name}: {int(np.sum(reason == 'invalid'))} of {batch} episodes ended "
            f"'invalid': planner {planner.name!r} or controller {controller.name!r} returned a "
            f"non-finite reference or command (episode {first}, period {end_step[first]})",
            stacklevel=2,
        )
    odometry_error = np.hypot(ends[ERROR_X], ends[ERROR_Y])
    result = metrics.finish(state[:STALL], reason, end_step, s.dt, odometry_error)
    trajectory = {} if recorder is None else recorder.trajectory(k + 1)
    return EpisodeResult(
        scenario, result, end_step, ctx.spec.radius, trajectory, robot.episode_log()
    )
