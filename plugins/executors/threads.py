"""Thread executor: tasks on threads of this process, for batches whose periods run compiled.

The loop's compiled path (fapf_core.fused) releases the GIL, so threads run batches of the
built-in plugins in parallel on every core, without forking, pickling or a worker's start-up;
plugins in plain Python hold the GIL most of the time and gain little.  As on Dask's worker
threads, a study's `timeout` cannot stop a running task here (SIGALRM reaches the main thread
only), and a crash in a plugin takes the whole process: use the process pool for such plugins.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Any

from fapf_core.study.executor import Executor


class ThreadExecutor(Executor):
    name = "threads"
    summary = "Run trials on threads of this process (compiled plugins use every core)"

    def __init__(self, params: Any = None) -> None:
        super().__init__(params)
        self.pool = ThreadPoolExecutor(self.workers, thread_name_prefix="fapf")

    def run(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Iterator[Any]:
        futures = [self.pool.submit(fn, task) for task in tasks]
        for future in as_completed(futures):
            yield future.result()

    def cancel(self) -> None:
        """Drop the pending tasks and let the running ones end."""
        self.pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)
