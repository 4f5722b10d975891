"""A linguistic variable: a universe [lo, hi] and ordered labels, each with its membership."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .membership import MF

Array = np.ndarray


@dataclass(frozen=True)
class Variable:
    """Labels in order (NB ... PB); inputs outside [lo, hi] are clipped to the universe."""

    name: str
    lo: float
    hi: float
    terms: dict[str, MF]

    def __post_init__(self) -> None:
        if not self.lo < self.hi:
            raise ValueError(f"variable {self.name!r}: need lo < hi, got [{self.lo}, {self.hi}]")
        sizes = {mf.batch for mf in self.terms.values()} - {1}
        if len(sizes) > 1:
            raise ValueError(f"variable {self.name!r}: MF batch sizes differ: {sorted(sizes)}")

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(self.terms)

    @property
    def batch(self) -> int:
        """P: 1 when every MF is shared by the batch, else the number of parameter sets."""
        return max(mf.batch for mf in self.terms.values())

    def fuzzify(self, x: Array, *, axis: int = -1) -> Array:
        """Memberships (B, L) of crisp values x (B,); axis=0 gives them label-major (L, B)."""
        x = np.clip(np.asarray(x, dtype=float), self.lo, self.hi)
        return np.stack([mf(x) for mf in self.terms.values()], axis=axis)

    def grid(self, n: int) -> Array:
        """n evenly spaced points over the universe."""
        return np.linspace(self.lo, self.hi, n)

    def on_grid(self, grid: Array) -> Array:
        """Membership of every label on a grid: (P, L, N)."""
        rows = [
            np.broadcast_to(mf(grid[None, :]), (self.batch, len(grid)))
            for mf in self.terms.values()
        ]
        return np.stack(rows, axis=1)
