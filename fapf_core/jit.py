"""Compiled kernels: the one numba configuration of fapf's built-in hot paths.

A kernel is a plain Python function over numpy arrays and numbers, compiled by numba on first
use and cached on disk, so a fresh process loads it instead of compiling: in ``__pycache__``
beside its module (for an editable install, the source tree: CI keeps it with the checkout), or,
where the install cannot be written, in the user's cache folder (``$XDG_CACHE_HOME/numba``, else
``~/.cache/numba``); ``NUMBA_CACHE_DIR`` picks another folder.  Numba checks only the defining
module's source: after editing a helper kernel that another module's kernel calls, delete that
module's cache files (``*.nbi``, ``*.nbc``).  With ``NUMBA_DISABLE_JIT=1`` the same functions
run as Python, slowly: there is one implementation of each algorithm.

Kernels keep numpy's semantics (``error_model="numpy"``: 1/0 is inf, not an exception) and its
arithmetic (no fastmath), so that they reproduce the numpy results they replaced bit for bit
where the order of operations is kept.  Plugin interfaces stay numpy: a kernel is an
implementation detail of a built-in plugin, never part of the plugin API.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TextIO, TypeVar

import numba
from numba.core import event

F = TypeVar("F", bound=Callable[..., Any])
TWO_PI = 2.0 * math.pi
#: about how long the first run after install compiles the kernels it needs, s (on the 2-core
#: machine; bench/bench_startup.py measures it)
COMPILE_SECONDS = 30


def kernel(fn: F) -> F:
    """Compile `fn` with the project's settings (cached, GIL released, numpy error model)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)  # type: ignore[return-value]


def inline(fn: F) -> F:
    """A kernel's helper compiled into each kernel that calls it (numba's inline="always"): a
    call costs about 15 ns per array it takes, too much for helpers called per batch item."""
    return numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(fn)  # type: ignore[return-value]


@kernel
def wrap(angle: float) -> float:
    """An angle wrapped to (-pi, pi], as mathutil.wrap (numpy's float remainder)."""
    return math.pi - (math.pi - angle) % TWO_PI


@kernel
def minimum(a: float, b: float) -> float:
    """The smaller of two numbers, NaN if either is, as np.minimum."""
    return a if a < b or math.isnan(a) else b


@kernel
def maximum(a: float, b: float) -> float:
    """The larger of two numbers, NaN if either is, as np.maximum."""
    return a if a > b or math.isnan(a) else b


class _Announcement(event.Listener):
    """Prints one line when the first kernel starts to compile instead of loading."""

    def __init__(self, stream: TextIO) -> None:
        self.stream, self.done = stream, False

    def on_start(self, event: event.Event) -> None:
        if not self.done:
            self.done = True
            print(
                f"fapf: compiling kernels (first run after install, about {COMPILE_SECONDS} s)",
                file=self.stream,
                flush=True,
            )

    def on_end(self, event: event.Event) -> None:
        """Nothing: one line at the start says it all."""


def announce_compiling(stream: TextIO) -> None:
    """From now on, say once on `stream` when a kernel compiles: the disk cache is cold (the
    first run after install, or after an edit), so the wait is not a hang.  Numba reports
    every compilation and none of the loads from its cache, so the line appears exactly when
    compiling happens."""
    event.register("numba:compile", _Announcement(stream))
