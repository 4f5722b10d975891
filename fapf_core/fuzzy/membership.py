"""Membership functions, batch first: every parameter may be a scalar or one value per batch item.

Shapes (parameter order as in scikit-fuzzy; MATLAB's sigmf takes (slope, centre) instead):

- ``tri(a, b, c)``: rises from a to 1 at b, falls to c; a == b or b == c makes a shoulder.
- ``trap(a, b, c, d)``: rises a..b, is 1 on [b, c], falls c..d; a == b or c == d as above.
- ``sigmoid(centre, slope)``: 1 / (1 + exp(-slope (x - centre))); negative slope falls.
- ``dsigmoid(c1, s1, c2, s2)``: sigmoid(c1, s1) - sigmoid(c2, s2) (MATLAB dsigmf), clipped to
  [0, 1] so that a membership is never negative when the two slopes differ.
- ``gauss(mean, sigma)``: exp(-(x - mean)^2 / (2 sigma^2)).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

Array = np.ndarray


def _ramp(x: Array, lo: Any, hi: Any) -> Array:
    """0 at or below lo, 1 at or above hi, linear between; a step at lo when lo == hi."""
    width = np.asarray(hi - lo, dtype=float)
    if np.all(width > 0):
        out = np.subtract(x, lo)
        out /= width
        return np.minimum(np.maximum(out, 0.0, out=out), 1.0, out=out)
    safe = np.where(width > 0, width, 1.0)
    return np.where(width > 0, np.clip((x - lo) / safe, 0.0, 1.0), (x >= lo).astype(float))


def trimf(x: Any, a: Any, b: Any, c: Any) -> Array:
    """Triangle with feet a, c and peak b."""
    x = np.asarray(x, dtype=float)
    return np.minimum(_ramp(x, a, b), _ramp(-x, -c, -b))


def trapmf(x: Any, a: Any, b: Any, c: Any, d: Any) -> Array:
    """Trapezoid with feet a, d and plateau [b, c]."""
    x = np.asarray(x, dtype=float)
    return np.minimum(_ramp(x, a, b), _ramp(-x, -d, -c))


def sigmf(x: Any, centre: Any, slope: Any) -> Array:
    """Sigmoid crossing 0.5 at `centre`."""
    from scipy.special import expit  # imported when first drawn or tabulated: a faster start

    return expit(slope * (np.asarray(x, dtype=float) - centre))


def dsigmf(x: Any, c1: Any, s1: Any, c2: Any, s2: Any) -> Array:
    """Difference of two sigmoids (a smooth bump between c1 and c2 when s1, s2 > 0)."""
    return np.clip(sigmf(x, c1, s1) - sigmf(x, c2, s2), 0.0, 1.0)


def gaussmf(x: Any, mean: Any, sigma: Any) -> Array:
    """Gaussian bump."""
    return np.exp(-((np.asarray(x, dtype=float) - mean) ** 2) / (2.0 * sigma**2))


SHAPES: dict[str, tuple[Callable[..., Array], int]] = {
    "tri": (trimf, 3),
    "trap": (trapmf, 4),
    "sigmoid": (sigmf, 2),
    "dsigmoid": (dsigmf, 4),
    "gauss": (gaussmf, 2),
}


@dataclass(frozen=True)
class MF:
    """One membership function; `params` is (P, k) with P = 1 (shared) or one row per item."""

    shape: str
    params: Array

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"unknown membership shape {self.shape!r}; known: {', '.join(SHAPES)}")
        k = SHAPES[self.shape][1]
        if self.params.ndim != 2 or self.params.shape[1] != k:
            raise ValueError(
                f"{self.shape} needs params of shape (P, {k}), got {self.params.shape}"
            )

    @classmethod
    def make(cls, shape: str, *params: Any) -> MF:
        """Build from scalars or (B,) arrays, one per parameter."""
        cols = np.broadcast_arrays(*(np.atleast_1d(np.asarray(p, dtype=float)) for p in params))
        return cls(shape, np.stack(cols, axis=1))

    @property
    def batch(self) -> int:
        """P: 1 when shared by the whole batch."""
        return int(self.params.shape[0])

    def __call__(self, x: Any) -> Array:
        """Membership of x; x (B,) gives (B,), a grid (1, N) gives (P, N)."""
        x = np.asarray(x, dtype=float)
        tail = (1,) * max(x.ndim - 1, 0)
        cols = [self.params[:, i].reshape((-1, *tail)) for i in range(self.params.shape[1])]
        return SHAPES[self.shape][0](x, *cols)
