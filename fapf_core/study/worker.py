"""What an executor runs: one batched rollout of trials, returned as table rows.

A rollout that raises (or calls sys.exit) or exceeds the timeout is retried trial by trial,
so only the failing trials become error or timeout rows (with their traceback) and the others
keep their results.  The timeout is enforced with SIGALRM where the task runs on a process's
main thread (in-process and process-pool executors; Dask runs tasks on worker threads).
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import threading
import time
import traceback
import warnings
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd

from ..build import ROLES, rollout
from ..episode import EpisodeResult, LoopSettings
from ..registry import get_registry
from ..scenario import Scenario
from .trial import Trial, canonical


class RolloutTimeout(Exception):
    """The rollout ran longer than the study's executor.timeout."""


@dataclass(frozen=True)
class BatchTask:
    """Everything a worker needs, picklable: the trials, loop settings and what to record."""

    trials: tuple[Trial, ...]
    loop: dict[str, float]
    record: bool
    stride: int
    timeout: float | None


@dataclass
class BatchResult:
    rows: list[dict[str, Any]]
    trajectories: pd.DataFrame | None
    frames: pd.DataFrame | None = None  # the robot's log (serial frames), keyed by trial_id


@contextmanager
def _deadline(seconds: float | None) -> Iterator[None]:
    usable = seconds is not None and threading.current_thread() is threading.main_thread()
    if not usable:
        yield
        return

    def _expired(signum: int, frame: Any) -> None:
        raise RolloutTimeout(f"rollout exceeded the timeout of {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, _expired)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))  # type: ignore[arg-type]
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


Tables = tuple[pd.DataFrame | None, pd.DataFrame | None]


def _rollout(task: BatchTask, trials: tuple[Trial, ...]) -> tuple[list[dict], Tables]:
    first = trials[0]
    result = rollout(
        first.scenario,
        first.plugins,
        {role: [t.params[role] for t in trials] for role in ROLES},
        [t.seed for t in trials],
        LoopSettings(**task.loop, record=task.record),
    )
    metrics = result.metrics_frame().drop(columns="episode").to_dict("records")
    rows = [{**m, "status": "ok"} for m in metrics]
    return [_plain(r) for r in rows], episode_tables(result, trials, task)


def episode_tables(result: EpisodeResult, trials: tuple[Trial, ...], task: BatchTask) -> Tables:
    """The trajectory (when recorded, every `stride`-th step) and the robot's log (always: the
    frames of a physical trial are its raw data), both keyed by trial_id instead of episode."""
    traj = None
    if task.record:
        traj = result.trajectory_frame()
        traj = _by_trial(traj[traj["step"] % task.stride == 0], trials)
    log = result.robot_log
    frames = _by_trial(log, trials) if isinstance(log, pd.DataFrame) and len(log) else None
    return traj, frames


def _by_trial(frame: pd.DataFrame, trials: tuple[Trial, ...]) -> pd.DataFrame:
    frame = frame.copy()
    frame.insert(0, "trial_id", np.asarray([t.trial_id for t in trials])[frame.pop("episode")])
    return frame.reset_index(drop=True)


def _plain(row: dict[str, Any]) -> dict[str, Any]:
    """numpy scalars to Python ones, so every executor produces identical Parquet types."""
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in row.items()}


def _failure(status: str, exc: BaseException) -> dict[str, Any]:
    return {
        "status": status,
        "error": f"{type(exc).__name__}: {exc}",
        "traceback": "".join(traceback.format_exception(exc)),
    }


def run_batch(task: BatchTask) -> BatchResult:
    """Run the task's trials as one rollout (or one by one after a failure or a timeout)."""
    start = time.perf_counter()
    tables: list[Tables] = []
    try:
        rows = _attempt(task, task.trials, tables)
    except (RolloutTimeout, Exception, SystemExit) as exc:
        if len(task.trials) == 1:
            rows = [_failure("timeout" if isinstance(exc, RolloutTimeout) else "error", exc)]
        else:
            rows = [_alone(task, trial, tables) for trial in task.trials]
    return _finish(task, rows, time.perf_counter() - start, tables)


def _attempt(task: BatchTask, trials: tuple[Trial, ...], tables: list[Tables]) -> list[dict]:
    """One rollout of `trials` within the task's timeout; its tables go to `tables`."""
    with _deadline(task.timeout):
        rows, tabled = _rollout(task, trials)
    tables.append(tabled)
    return rows


def _alone(task: BatchTask, trial: Trial, tables: list[Tables]) -> dict[str, Any]:
    """The row of one trial run on its own: its metrics, or why it failed."""
    try:
        (row,) = _attempt(task, (trial,), tables)
        return row
    except RolloutTimeout as exc:
        return _failure("timeout", exc)
    except (Exception, SystemExit) as exc:  # a plugin's sys.exit must not end the study
        return _failure("error", exc)


def _finish(task: BatchTask, rows: list[dict], wall: float, tables: list[Tables]) -> BatchResult:
    worker = f"{socket.gethostname()}:{os.getpid()}"
    for trial, row in zip(task.trials, rows, strict=True):
        row.update(
            trial_id=trial.trial_id, wall_time=wall, batch_size=len(task.trials), worker=worker
        )
    return BatchResult(rows, _concat(t[0] for t in tables), _concat(t[1] for t in tables))


def split(task: BatchTask) -> list[BatchTask]:
    """The task as one task per trial (to find the trial that kills its worker)."""
    return [replace(task, trials=(trial,)) for trial in task.trials]


def lost_result(task: BatchTask, reason: str) -> BatchResult:
    """Error rows for the trials of a task whose worker died, saying so."""
    error = f"WorkerDied: {reason} (a crash, a kill, or os._exit in a plugin)"
    rows = [{"status": "error", "error": error, "traceback": ""} for _ in task.trials]
    return _finish(task, rows, 0.0, [])


def prime(
    scenario: Scenario, plugins: Mapping[str, str], params: Mapping[str, Mapping[str, Any]]
) -> None:
    """Run two control periods of one episode here (the first in Python, the second in the
    compiled loop), to load (or compile, when the disk cache is cold) the kernels its plugins
    use: a process pool forked afterwards inherits them, and
    workers spawned afterwards find them in the cache, instead of each compiling them.

    Robots that need hardware are left out.  Errors are ignored: the episode's own run raises
    them again, where they are reported."""
    if get_registry().get("robot", plugins["robot"]).requires_hardware:
        return
    one = {role: [params[role]] for role in ROLES}
    with warnings.catch_warnings(), contextlib.suppress(Exception):
        warnings.simplefilter("ignore")  # the episode's own run warns
        rollout(
            scenario, plugins, one, [0], LoopSettings(record=False, max_time=2 * LoopSettings.dt)
        )


def warm_up(tasks: Iterable[BatchTask]) -> None:
    """`prime` with the first trial of each kind of rollout among `tasks` (the same plugins and
    non-numeric parameters, such as a robot's `model`, run the same kernels)."""
    kinds: dict[str, Trial] = {}
    for task in tasks:
        trial = task.trials[0]
        fixed = {
            role: {k: v for k, v in values.items() if isinstance(v, str)}
            for role, values in trial.params.items()
        }
        kinds.setdefault(canonical({"plugins": trial.plugins, "fixed": fixed}), trial)
    for trial in kinds.values():
        prime(trial.scenario, trial.plugins, trial.params)


def _concat(parts: Iterable[pd.DataFrame | None]) -> pd.DataFrame | None:
    found = [p for p in parts if p is not None]
    return pd.concat(found, ignore_index=True) if found else None
