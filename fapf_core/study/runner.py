"""Run a study: skip the trials already stored, batch the rest, run them on an executor.

Each finished batch is committed at once (see `store.py`), so a run stopped by Ctrl-C, a
crash or SIGKILL resumes where it stopped and ends with exactly the rows of an uninterrupted
run.  The table does not depend on the executor, the batching or the worker count, except in
the columns of `store.RUN_COLUMNS`.
"""

from __future__ import annotations

import datetime as dt
import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from ..errors import ConfigError
from ..registry import get_registry
from .executor import Executor, Lost, open_executor
from .expand import Study
from .store import Breadcrumb, StudyStore
from .trial import Trial, group_trials
from .worker import BatchResult, BatchTask, lost_result, split, warm_up


def fapf_version() -> str:
    from .. import __version__

    return __version__


@dataclass
class RunSummary:
    out: Path
    total: int
    skipped: int  # already done before this run
    ran: int
    failed: int
    interrupted: bool


def config_row(study: Study, trial: Trial) -> dict[str, Any]:
    """The configuration columns of a trial: names, every parameter flattened, versions."""
    reg = get_registry()
    row: dict[str, Any] = {
        "trial_id": trial.trial_id,
        "trial_index": trial.index,
        "study": study.name,
        "scheme": trial.scheme,
        "scenario": trial.scenario_label,
        "seed": trial.seed,
        "fapf_version": fapf_version(),
    }
    for role, name in trial.plugins.items():
        info = reg.plugins[role][name]
        row[role] = name
        row[f"{role}_distribution"] = info.distribution
        row[f"{role}_version"] = info.version
        for key, value in trial.params[role].items():
            scalar = isinstance(value, (int, float, bool, str)) or value is None
            row[f"{role}.{key}"] = value if scalar else json.dumps(value)
    return row


def make_executor(
    study: Study,
    name: str | None,
    workers: int | None,
    scheduler: str | None,
    allow_file_scheduler: bool = False,
) -> Executor:
    """The executor the CLI options (or else the study file) ask for.

    A study file is data: its ``[executor] scheduler`` (an address fapf would connect to) is
    used only when the caller allows it (--allow-scheduler-from-file) or names one itself."""
    settings = study.spec.executor
    if settings.scheduler and not scheduler and not allow_file_scheduler:
        raise ConfigError(
            str(study.path),
            "executor.scheduler",
            f"a study file does not make fapf connect to {settings.scheduler!r} on its own: "
            "pass --scheduler ADDRESS, or --allow-scheduler-from-file to use this one",
        )
    return open_executor(
        name or ("dask" if scheduler else settings.name),
        settings.workers if workers is None else workers,
        scheduler or settings.scheduler,
    )


def tasks_for(study: Study, trials: list[Trial]) -> list[BatchTask]:
    spec = study.spec
    return [
        BatchTask(
            tuple(batch),
            spec.loop.model_dump(),
            spec.output.trajectories,
            spec.output.trajectory_stride,
            spec.executor.timeout,
        )
        for batch in group_trials(trials, spec.executor.max_batch)
    ]


def _commit(store: StudyStore, study: Study, task: BatchTask, result: BatchResult) -> int:
    by_id = {row["trial_id"]: row for row in result.rows}
    now = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    rows = [{**config_row(study, t), **by_id[t.trial_id], "finished_at": now} for t in task.trials]
    store.commit(rows, result.trajectories, result.frames)
    return sum(row["status"] != "ok" for row in rows)


def _run(
    runner: Executor, tasks: list[BatchTask], commit: Callable, store: StudyStore
) -> list[Lost]:
    """Run tasks on `runner`, committing each result; the tasks lost with a worker."""
    by_first = {t.trials[0].trial_id: t for t in tasks}
    lost = []
    for result in runner.run(Breadcrumb(store.root), tasks):
        if isinstance(result, Lost):
            lost.append(result)
        else:
            commit(by_first[result.rows[0]["trial_id"]], result)
    return lost


def run_study(
    study: Study,
    *,
    out: str | Path | None = None,
    executor: str | Executor | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> RunSummary:
    """Run every pending trial of `study`; Ctrl-C stops cleanly and keeps what is done.

    `executor` names an executor plugin (opened here with `workers` and `scheduler`, default:
    the study file's) or is one already open, which is used and left open for its caller.
    """
    store = StudyStore(study.out_dir(out))
    died = store.clear_stale()
    done = store.done_ids()
    unfinished = [label for trial_id, label in died.items() if trial_id not in done]
    if unfinished:
        trials = "; ".join(unfinished)
        warnings.warn(f"{study.name}: the previous run died while running {trials}", stacklevel=2)
    pending = [t for t in study.trials if t.trial_id not in done]
    skipped = len(study.trials) - len(pending)
    summary = RunSummary(store.root, len(study.trials), skipped, 0, 0, False)
    if not pending:
        return summary
    tasks = tasks_for(study, pending)
    warm_up(tasks)  # kernels loaded (or compiled) once, before a pool forks its workers
    tqdm.monitor_interval = 0  # no monitor thread: the pool forks its workers
    bar = tqdm(total=len(pending), unit="trial", disable=not progress, desc=study.name)
    if isinstance(executor, Executor):
        runner, owned = executor, False
    else:
        runner, owned = make_executor(study, executor, workers, scheduler), True

    def commit(task: BatchTask, result: BatchResult) -> None:
        summary.failed += _commit(store, study, task, result)
        summary.ran += len(task.trials)
        bar.update(len(task.trials))

    try:
        lost = _run(runner, tasks, commit, store)
        # trials lost with a worker: each again, then each still lost alone, so that only
        # the trial that kills its worker becomes an error row
        lost = _run(runner, [one for task in lost for one in split(task.task)], commit, store)
        for item in lost:
            for last in _run(runner, [item.task], commit, store):
                commit(last.task, lost_result(last.task, last.reason))
    except KeyboardInterrupt:
        summary.interrupted = True
        runner.cancel()
    finally:
        bar.close()
        if owned:
            runner.close()
    return summary
