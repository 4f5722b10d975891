"""Compiled kernels: the one numba configuration of fapf's built-in hot paths.

A kernel is a plain Python function over numpy arrays and numbers, compiled by numba on first
use and cached on disk (beside its module, or in the user's cache folder where the install is
read-only), so a fresh process loads it instead of compiling.  With ``NUMBA_DISABLE_JIT=1`` the
same functions run as Python, slowly: there is one implementation of each algorithm.

Kernels keep numpy's semantics (``error_model="numpy"``: 1/0 is inf, not an exception) and its
arithmetic (no fastmath), so that they reproduce the numpy results they replaced bit for bit
where the order of operations is kept.  Plugin interfaces stay numpy: a kernel is an
implementation detail of a built-in plugin, never part of the plugin API.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])
TWO_PI = 2.0 * math.pi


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
