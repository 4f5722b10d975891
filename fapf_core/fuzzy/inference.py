"""Mamdani inference, batch first: inputs (B,) each, output (B,); MF parameters shared or per item.

Steps: fuzzify each input; fire each rule with the AND operator (min or product) over its
antecedent memberships; clip each output MF at the strongest rule naming it (min implication,
max aggregation); defuzzify on a grid of `resolution` points over the output universe.  When no
rule fires the output is `default` (the universe midpoint unless given), never NaN.

With the centroid and output MFs shared by the batch, an exact fast path (fast.py) skips the
grid: vectorised for B > 1, on Python floats for B = 1.  `path="general"` forces the grid.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from .defuzz import EMPTY, GRID_METHODS, METHODS, from_moments, trapezoid_weights, weighted_average
from .fast import MAX_LABELS, CentroidTables
from .rules import RuleBase
from .variables import Variable

Array = np.ndarray
Path = Literal["auto", "general", "fast"]


class Mamdani:
    """A Mamdani fuzzy system over `inputs` with one `output`, ruled by `rules`."""

    def __init__(
        self,
        inputs: Sequence[Variable],
        output: Variable,
        rules: RuleBase,
        *,
        and_op: Literal["min", "prod"] = "min",
        defuzz: str = "centroid",
        resolution: int = 201,
        default: float | None = None,
    ) -> None:
        labels = tuple(v.labels for v in inputs)
        if rules.inputs != labels or rules.output != output.labels:
            raise ValueError("rule base labels do not match the variables' labels")
        if and_op not in ("min", "prod"):
            raise ValueError(f"and_op must be 'min' or 'prod', got {and_op!r}")
        if defuzz not in METHODS:
            raise ValueError(f"unknown defuzzifier {defuzz!r}; known: {', '.join(METHODS)}")
        self.inputs, self.output, self.rules = tuple(inputs), output, rules
        self.and_op, self.defuzz = and_op, defuzz
        self.default = (output.lo + output.hi) / 2 if default is None else float(default)
        self.grid = output.grid(resolution)
        self.out_mf = output.on_grid(self.grid)  # (P, K, N)
        self.w_area, self.w_moment = trapezoid_weights(self.grid)
        order = np.argsort(rules.consequents, kind="stable")
        self._inverse = np.argsort(order)
        self._antecedents = [rules.antecedents[order, j] for j in range(len(self.inputs))]
        present, starts = np.unique(rules.consequents[order], return_index=True)
        ends = [*starts[1:].tolist(), len(order)]
        self._blocks = list(zip(present.tolist(), starts.tolist(), ends, strict=True))
        self._fast = None
        self._empty = EMPTY * float(self.grid[-1] - self.grid[0])
        self._scalar_ok = False  # the float path needs the fast tables and shared input MFs
        if defuzz == "centroid" and self.out_mf.shape[0] == 1 and len(output.labels) <= MAX_LABELS:
            self._fast = CentroidTables(self.out_mf[0], self.w_area, self.w_moment)
            self._scalar_ok = all(v.batch == 1 for v in inputs)
            pairs = zip(rules.antecedents.tolist(), rules.consequents.tolist(), strict=True)
            self._lookup = {tuple(a): c for a, c in pairs}

    def memberships(self, *x: Array) -> list[Array]:
        """One (B, L_j) membership array per input."""
        if len(x) != len(self.inputs):
            raise ValueError(f"expected {len(self.inputs)} inputs, got {len(x)}")
        return [var.fuzzify(xi) for var, xi in zip(self.inputs, x, strict=True)]

    def activations(self, *x: Array) -> Array:
        """Firing strength of every rule (B, R), in the rule base's order."""
        return self._fire(*x)[self._inverse].T

    def _fire(self, *x: Array) -> Array:
        """Firing strengths label-major (R, B), rules sorted by consequent (fast, contiguous)."""
        if len(x) != len(self.inputs):
            raise ValueError(f"expected {len(self.inputs)} inputs, got {len(x)}")
        alpha = None
        for var, xi, ante in zip(self.inputs, x, self._antecedents, strict=True):
            term = var.fuzzify(xi, axis=0)[ante]
            if alpha is None:
                alpha = term
            else:
                alpha = np.minimum(alpha, term) if self.and_op == "min" else alpha * term
        assert alpha is not None
        return alpha

    def strengths(self, *x: Array) -> Array:
        """Strength of every output label (B, K) for inputs x: the strongest rule concluding it."""
        alpha = self._fire(*x)
        s = np.zeros((len(self.output.labels), alpha.shape[1]))
        for k, lo, hi in self._blocks:  # a loop: np.maximum.reduceat over axis 0 is slow
            s[k] = alpha[lo:hi].max(axis=0)
        return s.T

    def aggregate(self, s: Array) -> Array:
        """The aggregated output set on the grid (B, N)."""
        return np.minimum(s[:, :, None], self.out_mf).max(axis=1)

    def __call__(self, *x: Array, path: Path = "auto") -> Array:
        """Crisp output (B,) for inputs (B,) each."""
        if path == "auto" and self._scalar_ok and all(_single(xi) for xi in x):
            return np.array([self.scalar(*[xi.item() for xi in x])])
        if self._fast is not None and path != "general":
            s = self.strengths(*x)
            area, moment = self._fast.moments(s)
            return from_moments(area, moment, self._width, self.default)
        if path == "fast":
            raise ValueError("no fast path: needs the centroid and output MFs shared by the batch")
        s = self.strengths(*x)
        if self.defuzz == "weighted_average":
            centres = (self.out_mf * self.w_moment).sum(-1) / (self.out_mf * self.w_area).sum(-1)
            return weighted_average(s, centres, self.default)
        return GRID_METHODS[self.defuzz](self.grid, self.aggregate(s), self.default)

    @property
    def _width(self) -> float:
        return float(self.grid[-1] - self.grid[0])

    def scalar(self, *x: float) -> float:
        """One evaluation on Python floats (shared MFs, centroid): the B = 1 fast path."""
        if not self._scalar_ok:
            return float(self(*(np.array([xi]) for xi in x), path="general")[0])
        active = [var.scalar(xi) for var, xi in zip(self.inputs, x, strict=True)]
        use_min = self.and_op == "min"
        combos: list[tuple[tuple[int, ...], float]] = [((), 1.0)]
        for labels in active:
            combos = [
                ((*key, i), (lv if lv < m else m) if use_min else lv * m)
                for key, lv in combos
                for i, m in labels
            ]
        strengths: dict[int, float] = {}
        lookup = self._lookup
        for key, level in combos:
            label = lookup.get(key)
            if label is not None and level > strengths.get(label, 0.0):
                strengths[label] = level
        area, moment = self._fast.moments_scalar(strengths)  # type: ignore[union-attr]
        return moment / area if area > self._empty else self.default


def _single(x: Array) -> bool:
    """True for an array of shape (1,): the B = 1 call."""
    return getattr(x, "shape", None) == (1,)
