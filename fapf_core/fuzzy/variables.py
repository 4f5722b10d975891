"""A linguistic variable: a universe [lo, hi] and ordered labels, each with its membership."""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np

from .membership import MF

Array = np.ndarray


@dataclass(frozen=True)
class Variable:
    """Labels in order (NB ... PB); inputs outside [lo, hi] are clipped to the universe.

    When every MF is a shared triangle or trapezoid, the memberships are one piecewise-linear
    table over the sorted breakpoints, and fuzzifying is a search plus an interpolation.
    """

    name: str
    lo: float
    hi: float
    terms: dict[str, MF]
    _table: tuple[Array, Array] | None = field(init=False, repr=False, compare=False)
    _segments: tuple[list[float], list[list[tuple[int, float, float]]]] | None = field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        if not self.lo < self.hi:
            raise ValueError(f"variable {self.name!r}: need lo < hi, got [{self.lo}, {self.hi}]")
        sizes = {mf.batch for mf in self.terms.values()} - {1}
        if len(sizes) > 1:
            raise ValueError(f"variable {self.name!r}: MF batch sizes differ: {sorted(sizes)}")
        table = self._piecewise_linear()
        object.__setattr__(self, "_table", table)
        object.__setattr__(self, "_segments", None if table is None else _segments(*table))

    def _piecewise_linear(self) -> tuple[Array, Array] | None:
        mfs = list(self.terms.values())
        if self.batch != 1 or any(mf.shape not in ("tri", "trap") for mf in mfs):
            return None
        points = np.concatenate([mf.params[0] for mf in mfs] + [np.array([self.lo, self.hi])])
        bp = np.unique(np.clip(points, self.lo, self.hi))
        values = self._direct(bp, axis=1)
        mid = (bp[:-1] + bp[1:]) / 2
        if np.abs(self._direct(mid, axis=1) - (values[:-1] + values[1:]) / 2).max() > 1e-12:
            return None  # a step inside the universe: not one linear piece per segment
        return bp, values

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(self.terms)

    @property
    def batch(self) -> int:
        """P: 1 when every MF is shared by the batch, else the number of parameter sets."""
        return max(mf.batch for mf in self.terms.values())

    def _direct(self, x: Array, axis: int) -> Array:
        return np.stack([mf(x) for mf in self.terms.values()], axis=axis)

    def fuzzify(self, x: Array, *, axis: int = -1) -> Array:
        """Memberships (B, L) of crisp values x (B,); axis=0 gives them label-major (L, B)."""
        x = np.clip(np.asarray(x, dtype=float), self.lo, self.hi)
        if self._table is None:
            return self._direct(x, axis)
        bp, values = self._table
        j = np.clip(np.searchsorted(bp, x, side="right"), 1, len(bp) - 1)
        t = (x - bp[j - 1]) / (bp[j] - bp[j - 1])
        left = values[j - 1]
        mu = left + t[:, None] * (values[j] - left)
        return mu.T.copy() if axis == 0 else mu

    def scalar(self, x: float) -> list[tuple[int, float]]:
        """(label index, membership) of the labels a float belongs to (shared MFs only)."""
        x = min(max(x, self.lo), self.hi)
        if self._segments is None:
            mu = [(i, mf.scalar(x)) for i, mf in enumerate(self.terms.values())]
            return [(i, m) for i, m in mu if m > 0]
        bp, segments = self._segments
        j = min(max(bisect_right(bp, x), 1), len(bp) - 1)
        t = (x - bp[j - 1]) / (bp[j] - bp[j - 1])
        mu = [(i, v + t * dv) for i, v, dv in segments[j - 1]]
        return [(i, m) for i, m in mu if m > 0]

    def grid(self, n: int) -> Array:
        """n evenly spaced points over the universe."""
        return np.linspace(self.lo, self.hi, n)

    def on_grid(self, grid: Array) -> Array:
        """Membership of every label on a grid: (P, L, N)."""
        shape = (self.batch, len(grid))
        rows = [np.broadcast_to(mf(grid[None, :]), shape) for mf in self.terms.values()]
        return np.stack(rows, axis=1)


def _segments(bp: Array, values: Array) -> tuple[list[float], list[list[tuple[int, float, float]]]]:
    """Per segment, the labels not zero on it as (index, value at the left end, rise)."""
    rows = []
    for j in range(len(bp) - 1):
        left, right = values[j], values[j + 1]
        live = np.flatnonzero((left > 0) | (right > 0)).tolist()
        rows.append([(i, float(left[i]), float(right[i] - left[i])) for i in live])
    return bp.tolist(), rows
