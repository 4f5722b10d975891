"""Process-pool executor (the default): one worker process per core on this machine.

Workers are forked where the OS allows it, so they start with fapf already imported; they
ignore SIGINT so that Ctrl-C reaches only the study runner, which then drops the pending tasks
and waits for the running ones.  A worker whose parent dies (a SIGKILL of the runner) exits
within a second instead of living on as an orphan.  When a worker dies under a task (a crash
or os._exit in a plugin), the pool is rebuilt and the tasks it took with it are reported Lost.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from fapf_core.study.executor import Executor, Lost

PARENT_POLL = 0.5  # s between a worker's checks that its parent still lives


def _init_worker(parent: int) -> None:
    """Ignore Ctrl-C (the runner handles it) and exit when the parent process is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()


def _exit_with_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL)
    os._exit(1)


class PoolExecutor(Executor):
    name = "pool"
    summary = "Run trials on a local process pool (all cores unless --workers)"

    def __init__(self, params: Any = None) -> None:
        super().__init__(params)
        self.pool = self._start()
        self.futures: dict[Future, Any] = {}

    def _start(self) -> ProcessPoolExecutor:
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        return ProcessPoolExecutor(
            self.workers, mp_context=context, initializer=_init_worker, initargs=(os.getpid(),)
        )

    def run(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Iterator[Any]:
        self.futures = {self.pool.submit(fn, task): task for task in tasks}
        broken = False
        for future in as_completed(self.futures):
            try:
                yield future.result()
            except BrokenProcessPool:
                broken = True
                yield Lost(self.futures[future], "a worker process died while it ran")
        if broken:  # every task of the broken pool has been reported: start a fresh one
            self.pool.shutdown(wait=True)
            self.pool = self._start()

    def cancel(self) -> None:
        """Drop the pending tasks and let the running ones end (at most one rollout per worker).

        Terminating busy workers instead makes the pool's manager thread fail on the cancelled
        futures (InvalidStateError), which is not a clean stop."""
        self.pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)
