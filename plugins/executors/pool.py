"""Process-pool executor (the default): one worker process per core on this machine.

Workers are forked where the OS allows it, so they start with fapf already imported; they
ignore SIGINT so that Ctrl-C reaches only the study runner, which then drops the pending tasks
and waits for the running ones.
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from typing import Any

from fapf_core.study.executor import Executor


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class PoolExecutor(Executor):
    name = "pool"
    summary = "Run trials on a local process pool (all cores unless --workers)"

    def __init__(self, params: Any = None) -> None:
        super().__init__(params)
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        self.pool = ProcessPoolExecutor(
            self.workers, mp_context=context, initializer=_ignore_sigint
        )
        self.futures: list[Future] = []

    def run(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Iterator[Any]:
        self.futures = [self.pool.submit(fn, task) for task in tasks]
        for future in as_completed(self.futures):
            yield future.result()

    def cancel(self) -> None:
        """Drop the pending tasks and let the running ones end (at most one rollout per worker).

        Terminating busy workers instead makes the pool's manager thread fail on the cancelled
        futures (InvalidStateError), which is not a clean stop."""
        self.pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)
