"""The closed loop: sense -> plan -> control -> act at a fixed period, for B episodes at once.

An episode ends when the robot's true position is within the goal tolerance ("goal"), its
footprint touches an obstacle ("collision"), it leaves the world bounds ("out_of_bounds"),
it has made no headway for `stall_time` ("stall": the local-minimum case, see
fapf_core.stall), when a planner's reference or a controller's command is not finite
("invalid", with a warning: a NaN would otherwise run on as a NaN pose), or at the scenario's
time limit ("timeout").

A period's bookkeeping of the whole batch (metrics, stall detection, endings) is one compiled
call (fapf_core.endings); an episode that ended keeps its values while the batch steps on
without it.  The first period runs in Python, calling each plugin's methods; the rest run in
the compiled loop (fapf_core.fused) when every plugin has kernels for its period and no
trajectory is recorded, else in Python too.  Both give the same results bit for bit.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import endings
from .fused import compiled_loop
from .interfaces import BatchPlugin, Controller, Observation, Planner, Reference, Robot, Truth
from .scenario import Scenario

if TYPE_CHECKING:
    import pandas as pd

Array = np.ndarray
REASONS = endings.REASONS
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
        import pandas as pd  # imported when a table is asked for: fapf starts faster

        frame = pd.DataFrame({k: np.asarray(v) for k, v in self.metrics.items()})
        frame.insert(0, "episode", np.arange(self.batch))
        return frame

    def trajectory_frame(self) -> pd.DataFrame:
        """Long format: one row per (episode, step), only the steps each episode ran."""
        import pandas as pd  # as in metrics_frame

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


class _PythonLoop:
    """Periods of a batch, each plugin's method in turn; `obs` is the last observation."""

    def __init__(
        self,
        robot: Robot,
        planner: Planner,
        controller: Controller,
        state: Array,
        limits: Array,
        world: Any,
        dt: float,
        recorder: _Recorder | None,
        truth: Truth,
    ) -> None:
        self.robot, self.planner, self.controller = robot, planner, controller
        self.state, self.limits, self.dt, self.recorder = state, limits, dt, recorder
        self.goal_at, self.truth = world.goal_at, truth

    def run(self, first: int, last: int) -> tuple[int, bool]:
        """Periods first .. last - 1, or until every episode ended; returns the periods done
        and whether any episode still runs."""
        for k in range(first, last):
            obs = self.obs = self.robot.sense()
            ref = self.planner.plan(obs)
            cmd = self.controller.control(ref, obs)
            if self.recorder is not None:
                self.recorder.add(k, obs, ref, cmd.values, self.truth)
            self.robot.act(cmd)
            truth = self.truth = self.robot.truth()
            t = (k + 1) * self.dt
            running = endings.bookkeeping(
                self.state,
                self.limits,
                k + 1,
                t,
                self.goal_at(t),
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
                return k + 1, False
        return last, True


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
    state = endings.start(truth, world.goal_at(0.0))
    limits = np.array(
        [tolerance, *world.bounds[:4], s.stall_progress, s.stall_radius, s.stall_time], float
    )
    limit = scenario.time_limit if s.max_time is None else min(scenario.time_limit, s.max_time)
    steps = max(1, int(round(limit / s.dt)))
    recorder = _Recorder(steps) if s.record else None
    loop = _PythonLoop(robot, planner, controller, state, limits, world, s.dt, recorder, truth)
    periods, running = loop.run(0, 1)
    if running:  # the first period ran in Python, with its checks; the rest compiled if it can
        compiled = (
            None
            if recorder is not None
            else compiled_loop(robot, planner, controller, loop.obs, state, limits, world, s.dt)
        )
        periods, _ = (compiled or loop).run(1, steps)
    reason, end_step, result = endings.finish(state, periods, s.dt)
    if np.any(reason == "invalid"):
        first = int(np.argmax(reason == "invalid"))
        warnings.warn(
            f"{scenario.name}: {int(np.sum(reason == 'invalid'))} of {batch} episodes ended "
            f"'invalid': planner {planner.name!r} or controller {controller.name!r} returned a "
            f"non-finite reference or command (episode {first}, period {end_step[first]})",
            stacklevel=2,
        )
    trajectory = {} if recorder is None else recorder.trajectory(periods)
    return EpisodeResult(
        scenario, result, end_step, ctx.spec.radius, trajectory, robot.episode_log()
    )
