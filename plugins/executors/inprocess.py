"""In-process executor: tasks run one after another in the calling process (debugging, tests)."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

from fapf_core.study.executor import Executor


class InProcessExecutor(Executor):
    name = "inprocess"
    summary = "Run trials one batch after another in this process"

    @property
    def workers(self) -> int:
        """One: this process, whatever `workers` says (callers size their chunks by it)."""
        return 1

    def run(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Iterator[Any]:
        for task in tasks:
            yield fn(task)
