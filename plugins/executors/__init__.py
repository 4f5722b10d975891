"""Built-in executors for study trials: in-process, process pool (default), Dask, threads."""

from fapf_core.hookspecs import hookimpl

from .dask import DaskExecutor
from .inprocess import InProcessExecutor
from .pool import PoolExecutor
from .threads import ThreadExecutor


@hookimpl
def fapf_executors() -> list[type]:
    return [InProcessExecutor, PoolExecutor, DaskExecutor, ThreadExecutor]
