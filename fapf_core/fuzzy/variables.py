"""A linguistic variable: a universe [lo, hi] and ordered labels, each with its membership."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .membership import MF

Array = np.ndarray


@dataclass(frozen=True)
class Variable:
    """Labels in order (NB ... PB); inputs outside [lo, hi] are clipped to the universe.

    When every MF is a triangle or trapezoid (shared or per item) without a step inside the
    universe, all labels are fuzzified at once from their ramps: min((x - a)/(b - a),
    (d - x)/(d - c)) clipped to [0, 1], the same arithmetic as trimf/trapmf.  Each item's
    memberships are then computed from its own parameters alone, whatever the batch holds.
    """

    name: str
    lo: float
    hi: float
    terms: dict[str, MF]
    _ramps: tuple[Array, Array, Array, Array] | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.lo < self.hi:
            raise ValueError(f"variable {self.name!r}: need lo < hi, got [{self.lo}, {self.hi}]")
        sizes = {mf.batch for mf in self.terms.values()} - {1}
        if len(sizes) > 1:
            raise ValueError(f"variable {self.name!r}: MF batch sizes differ: {sorted(sizes)}")
        object.__setattr__(self, "_ramps", self._linear_ramps())

    def _linear_ramps(self) -> tuple[Array, Array, Array, Array] | None:
        """(a, b - a, d, d - c) label-major (L, P); a shoulder at an edge never leaves 1."""
        mfs = list(self.terms.values())
        if any(mf.shape not in ("tri", "trap") for mf in mfs):
            return None
        rows = [mf.params[:, [0, 1, 1, 2]] if mf.shape == "tri" else mf.params for mf in mfs]
        a, b, c, d = np.moveaxis(np.stack(np.broadcast_arrays(*rows)), -1, 0)
        rise, fall = b - a, d - c
        if np.any((rise <= 0) & (a > self.lo)) or np.any((fall <= 0) & (d < self.hi)):
            return None  # a step inside the universe: leave it to the MFs themselves
        # a vertical edge at or beyond the universe: a ramp that is >= 1 on all of [lo, hi]
        a = np.where(rise > 0, a, self.lo - 1.0)
        d = np.where(fall > 0, d, self.hi + 1.0)
        return a, np.where(rise > 0, rise, 1.0), d, np.where(fall > 0, fall, 1.0)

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
        x = np.minimum(np.maximum(x, self.lo), self.hi)  # ufuncs: np.clip costs more per call
        if self._ramps is None:
            return self._direct(x, axis)
        a, rise, d, fall = self._ramps
        mu = np.minimum((x - a) / rise, (d - x) / fall)
        np.minimum(np.maximum(mu, 0.0, out=mu), 1.0, out=mu)
        return mu if axis == 0 else mu.T

    def grid(self, n: int) -> Array:
        """n evenly spaced points over the universe."""
        return np.linspace(self.lo, self.hi, n)

    def on_grid(self, grid: Array) -> Array:
        """Membership of every label on a grid: (P, L, N)."""
        shape = (self.batch, len(grid))
        rows = [np.broadcast_to(mf(grid[None, :]), shape) for mf in self.terms.values()]
        return np.stack(rows, axis=1)
