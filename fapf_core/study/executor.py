"""Base of executor plugins (hook `fapf_executors`): they run study tasks and yield results.

An executor is a context manager; `run(fn, tasks)` yields `fn(task)` results in completion
order, or `Lost(task, reason)` for a task whose worker process died under it (the runner
then retries its trials one by one); `cancel()` is called on Ctrl-C and should stop as
quickly as it can.  Results are written by the calling process, so an executor's workers need
no shared filesystem.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from ..params import Params, build_params, param


class ExecutorParams(Params):
    workers: int = param(0, lo=0, hi=4096, description="worker count; 0 uses every core")
    scheduler: str | None = param(None, description="address of an existing cluster")


def available_cores() -> int:
    """Cores this process may use (its affinity mask where the OS reports one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@dataclass(frozen=True)
class Lost:
    """A task that did not finish because its worker process died (a crash, a kill, or a
    plugin's os._exit): not the task's result, which the runner must then find otherwise."""

    task: Any
    reason: str


class Executor(ABC):
    """Runs tasks somewhere; subclasses choose where."""

    kind: ClassVar[str] = "executor"
    name: ClassVar[str]
    summary: ClassVar[str]
    Params: ClassVar[type[Params]] = ExecutorParams

    def __init__(self, params: Any = None) -> None:
        self.params = params if isinstance(params, Params) else self.Params(**(params or {}))

    @property
    def workers(self) -> int:
        return int(getattr(self.params, "workers", 0)) or available_cores()

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @abstractmethod
    def run(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Iterator[Any]:
        """Yield fn(task) (or Lost(task, reason)) for every task, in completion order."""

    def cancel(self) -> None:  # noqa: B027 - optional, the in-process executor has nothing to stop
        """Drop queued tasks and stop running ones (after Ctrl-C)."""

    def close(self) -> None:  # noqa: B027 - optional
        """Release workers."""


def open_executor(name: str, workers: int, scheduler: str | None) -> Executor:
    """Executor plugin `name` with `workers` (0: every core) and a cluster address, checked."""
    from ..registry import get_registry  # the registry imports this module for the base class

    cls = get_registry().get("executor", name)
    values = {"workers": workers, "scheduler": scheduler}
    executor: Executor = cls(build_params(cls.Params, values, source=f"executor {name}"))
    return executor
