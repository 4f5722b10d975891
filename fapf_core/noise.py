"""Counter-based random numbers: episode b's noise depends only on its seed and the step.

This keeps "same seed, identical episode" true whatever else runs in the same batch, with no
per-episode Python loop (a hash of (seed, step, channel) is computed for the whole batch).
"""

from __future__ import annotations

import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


def _splitmix(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def uniform(seeds: np.ndarray, counter: int, channels: int) -> np.ndarray:
    """Uniform (0, 1) numbers of shape (B, channels) for step `counter` of episodes `seeds`."""
    with np.errstate(over="ignore"):
        key = _splitmix(seeds.astype(np.uint64) * _GOLDEN + np.uint64(counter))
        z = _splitmix(key[:, None] + np.arange(1, channels + 1, dtype=np.uint64) * _GOLDEN)
    return ((z >> np.uint64(11)).astype(np.float64) + 0.5) / 9007199254740992.0


def gaussian(seeds: np.ndarray, counter: int, channels: int) -> np.ndarray:
    """Standard normal numbers (B, channels) by Box-Muller from two uniform draws."""
    u = uniform(seeds, counter, 2 * channels)
    return np.sqrt(-2.0 * np.log(u[:, :channels])) * np.cos(2.0 * np.pi * u[:, channels:])
