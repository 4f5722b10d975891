"""Counter-based random numbers: episode b's noise depends only on its seed and the step.

This keeps "same seed, identical episode" true whatever else runs in the same batch: number j
of step `counter` is a hash (splitmix64) of (seed, counter, j), computed where it is used, with
no generator state to carry.  Compiled scalar functions (fapf_core.jit).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import TWO_PI, kernel

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S11, _S27, _S30, _S31 = np.uint64(11), np.uint64(27), np.uint64(30), np.uint64(31)
_HALF_ULP, _TWO_53 = 0.5, 9007199254740992.0
#: no gaussian() number is larger in magnitude (its smallest uniform number is 2^-54)
MAX_GAUSSIAN = math.sqrt(-2.0 * math.log(_HALF_ULP / _TWO_53))


@kernel
def _splitmix(z: np.uint64) -> np.uint64:
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@kernel
def key(seed: np.uint64, counter: int) -> np.uint64:
    """The hash key of step `counter` of the episode with `seed`."""
    return _splitmix(np.uint64(seed) * _GOLDEN + np.uint64(counter))


@kernel
def uniform(key: np.uint64, channel: int) -> float:
    """Number `channel` (from 1) of a step's key: uniform in (0, 1)."""
    z = _splitmix(np.uint64(key) + np.uint64(channel) * _GOLDEN)  # all uint64: wrapping
    return (float(z >> _S11) + _HALF_ULP) / _TWO_53


@kernel
def gaussian(key: np.uint64, channel: int, channels: int) -> float:
    """Standard normal number `channel` (from 0) of a step's `channels`, by Box-Muller from the
    step's uniform numbers channel + 1 and channels + channel + 1."""
    radius = math.sqrt(-2.0 * math.log(uniform(key, channel + 1)))
    return radius * math.cos(TWO_PI * uniform(key, channels + channel + 1))
