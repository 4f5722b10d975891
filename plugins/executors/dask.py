"""Dask distributed executor: a LocalCluster by default, or an existing cluster (--scheduler).

Each task is one batched rollout, so per-task scheduling overhead (milliseconds) stays small
next to the rollout itself.  Workers must have the same fapf and plugins installed.  The
cluster starts (or is joined) at the first `run`, so a run with nothing to do starts none.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

from fapf_core.errors import ConfigError
from fapf_core.study.executor import Executor

CONNECT_TIMEOUT = "10s"  # to an existing scheduler: an unreachable address fails this fast


class DaskExecutor(Executor):
    name = "dask"
    summary = "Run trials on Dask distributed (LocalCluster, or --scheduler tcp://host:port)"

    def __init__(self, params: Any = None) -> None:
        super().__init__(params)
        try:
            import distributed  # noqa: F401 - checked now, started at the first run
        except ImportError as exc:  # optional dependency
            raise RuntimeError("the dask executor needs `pip install fapf[dask]`") from exc
        self.cluster: Any = None
        self.client: Any = None
        self.futures: list[Any] = []

    def _connect(self) -> Any:
        """The client: of the cluster at --scheduler, else of a new LocalCluster."""
        from distributed import Client, LocalCluster

        if self.client is None:
            address = self.params.scheduler  # type: ignore[attr-defined]
            if address:
                try:
                    self.client = Client(address, timeout=CONNECT_TIMEOUT)
                except OSError as exc:
                    raise ConfigError(
                        "--scheduler", address, f"no Dask scheduler answers there ({exc})"
                    ) from None
            else:
                self.cluster = LocalCluster(
                    n_workers=self.workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                )
                self.client = Client(self.cluster)
        return self.client

    def run(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Iterator[Any]:
        from distributed import as_completed

        self.futures = self._connect().map(fn, list(tasks), pure=False)
        for future in as_completed(self.futures):
            yield future.result()

    def cancel(self) -> None:
        if self.client is not None:
            self.client.cancel(self.futures)

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
