"""A linguistic variable: a universe [lo, hi] and ordered labels, each with its membership."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from .membership import MF

Array = np.ndarray


@dataclass(frozen=True)
class Ramps:
    """Triangles and trapezoids label-major, (L, P) each: mu = clip(min((x - a) / rise,
    (d - x) / fall), 0, 1) at x clipped to [lo, hi], the arithmetic of trimf/trapmf.

    Every item's memberships come from its own parameters alone, whatever the batch holds.
    """

    lo: Array
    hi: Array
    a: Array
    rise: Array
    d: Array
    fall: Array

    def __call__(self, x: Array) -> Array:
        """Memberships (L, B) of x (B,), or of x (L, B) holding each label's input."""
        x = np.minimum(np.maximum(x, self.lo), self.hi)  # ufuncs: np.clip costs more per call
        mu = np.minimum((x - self.a) / self.rise, (self.d - x) / self.fall)
        return np.minimum(np.maximum(mu, 0.0, out=mu), 1.0, out=mu)

    @classmethod
    def join(cls, parts: list[Ramps]) -> Ramps:
        """The labels of several variables in one (same P, or P = 1 broadcast)."""
        p = max(part.a.shape[1] for part in parts)

        def joined(name: str) -> Array:
            return np.concatenate([np.broadcast_to(getattr(r, name), (len(r.a), p)) for r in parts])

        return cls(*(joined(f.name) for f in fields(cls)))


@dataclass(frozen=True)
class Variable:
    """Labels in order (NB ... PB); inputs outside [lo, hi] are clipped to the universe.

    When every MF is a triangle or trapezoid (shared or per item) without a step inside the
    universe, all labels are fuzzified at once from their `ramps`.
    """

    name: str
    lo: float
    hi: float
    terms: dict[str, MF]
    ramps: Ramps | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.lo < self.hi:
            raise ValueError(f"variable {self.name!r}: need lo < hi, got [{self.lo}, {self.hi}]")
        sizes = {mf.batch for mf in self.terms.values()} - {1}
        if len(sizes) > 1:
            raise ValueError(f"variable {self.name!r}: MF batch sizes differ: {sorted(sizes)}")
        object.__setattr__(self, "ramps", self._linear_ramps())

    def _linear_ramps(self) -> Ramps | None:
        """The labels as ramps; a shoulder at an edge of the universe never leaves 1."""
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
        lo, hi = np.full((len(mfs), 1), self.lo), np.full((len(mfs), 1), self.hi)
        return Ramps(lo, hi, a, np.where(rise > 0, rise, 1.0), d, np.where(fall > 0, fall, 1.0))

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(self.terms)

    @property
    def batch(self) -> int:
        """P: 1 when every MF is shared by the batch, else the number of parameter sets."""
        return max(mf.batch for mf in self.terms.values())

    def select(self, rows: Array) -> Variable:
        """The same labels with per-item MF parameters taken at `rows` (shared ones kept)."""
        terms = {
            label: mf if mf.batch == 1 else MF(mf.shape, mf.params[rows])
            for label, mf in self.terms.items()
        }
        return Variable(self.name, self.lo, self.hi, terms)

    def _direct(self, x: Array, axis: int) -> Array:
        return np.stack([mf(x) for mf in self.terms.values()], axis=axis)

    def fuzzify(self, x: Array, *, axis: int = -1) -> Array:
        """Memberships (B, L) of crisp values x (B,); axis=0 gives them label-major (L, B)."""
        if self.ramps is None:
            return self._direct(np.clip(np.asarray(x, dtype=float), self.lo, self.hi), axis)
        mu = self.ramps(np.asarray(x, dtype=float))
        return mu if axis == 0 else mu.T

    def grid(self, n: int) -> Array:
        """n evenly spaced points over the universe."""
        return np.linspace(self.lo, self.hi, n)

    def on_grid(self, grid: Array) -> Array:
        """Membership of every label on a grid: (P, L, N)."""
        shape = (self.batch, len(grid))
        rows = [np.broadcast_to(mf(grid[None, :]), shape) for mf in self.terms.values()]
        return np.stack(rows, axis=1)
