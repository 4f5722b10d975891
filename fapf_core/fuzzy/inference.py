"""Mamdani inference, batch first: inputs (B,) each, output (B,); MF parameters shared or per item.

Steps: fuzzify each input; fire each rule with the AND operator (min or product) over its
antecedent memberships; clip each output MF at the strongest rule naming it (min implication,
max aggregation); defuzzify on a grid of `resolution` points over the output universe.  When no
rule fires the output is `default` (the universe midpoint unless given), never NaN.

With the centroid, a fast path skips the grid: exact up to levels rounded to 1e-9, with tables
per distinct set of MF parameters, and the same arithmetic for every batch size.  Two inputs
whose labels partition their universe, with the min AND (the paper's FLCs) take partition.py:
one compiled call per evaluation (compiled callers take `partition` and call its kernel).
Other systems take fast.py (at most 9 output labels), which `path="tables"` also forces: its
results are bit-identical to those of earlier versions.  The two differ in the last bits (about
1e-9).  `path="general"` forces the grid (any defuzzifier); `path="fast"` refuses to fall back
to it.  A path's tables are made at its first evaluation, or when `fast_path` is asked.

Batch invariance: on the fast path an item's output is bit-identical whatever else is in its
batch (elementwise arithmetic, exact max, additions in a fixed order); episodes can be chunked
freely and an optimiser may evaluate per-particle parameters in one batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property
from typing import Literal

import numpy as np

from .defuzz import GRID_METHODS, METHODS, from_moments, trapezoid_weights, weighted_average
from .fast import MAX_LABELS, CentroidTables
from .partition import PartitionCentroid, partition_centroid
from .rules import RuleBase
from .variables import Ramps, Variable

Array = np.ndarray
Path = Literal["auto", "fast", "tables", "general"]
REDUCEAT_BELOW = 64  # batch size from which the strongest rule per label is found block by block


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
        self.w_area, self.w_moment = trapezoid_weights(self.grid)
        order = np.argsort(rules.consequents, kind="stable")
        self._inverse = np.argsort(order)
        self._antecedents = [rules.antecedents[order, j] for j in range(len(self.inputs))]
        ramps = [v.ramps for v in self.inputs if v.ramps is not None]
        self._ramps = Ramps.join(ramps) if len(ramps) == len(self.inputs) else None
        if self._ramps is not None:  # label numbers across all inputs
            sizes = [len(v.labels) for v in self.inputs]
            self._input_of_label = np.repeat(np.arange(len(sizes)), sizes)
            starts = np.cumsum([0, *sizes[:-1]])
            self._antecedents = [a + n for a, n in zip(self._antecedents, starts, strict=True)]
        self._present, self._starts = np.unique(rules.consequents[order], return_index=True)
        ends = [*self._starts[1:].tolist(), len(order)]
        self._blocks = list(zip(self._present.tolist(), self._starts.tolist(), ends, strict=True))

    @property
    def fast_path(self) -> str | None:
        """Which fast centroid "auto" takes: "partition", "tables" or None (the grid); asking
        makes the path's tables, else its first evaluation does."""
        if self.partition is not None:
            return "partition"
        return "tables" if self._fast is not None else None

    @cached_property
    def partition(self) -> PartitionCentroid | None:
        """The partition path (partition.py) where it applies: its `packed` tables are what
        compiled callers evaluate with partition.partition_value."""
        if self.defuzz != "centroid" or self.and_op != "min":
            return None
        weights, empty = (self.w_area, self.w_moment), (self._width, self.default)
        return partition_centroid(self.inputs, self.output, self.rules, self.grid, weights, empty)

    @cached_property
    def _fast(self) -> CentroidTables | None:
        """The tables path (fast.py) where it applies."""
        if self.defuzz != "centroid" or len(self.output.labels) > MAX_LABELS:
            return None
        return self._centroid_tables()

    @cached_property
    def out_mf(self) -> Array:
        """The output MFs on the grid, (P, K, N)."""
        return self.output.on_grid(self.grid)

    def _centroid_tables(self) -> CentroidTables:
        """Tables for each distinct set of output MF parameters."""
        params = np.concatenate([mf.params for mf in self.output.terms.values()], axis=1)
        _, first, group = np.unique(params, axis=0, return_index=True, return_inverse=True)
        mfs = self.output.select(first).on_grid(self.grid)
        return CentroidTables(mfs, group.reshape(-1), self.w_area, self.w_moment)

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
        if self._ramps is not None:  # every input's labels in one evaluation
            mu = self._ramps(np.array(x, dtype=float).take(self._input_of_label, axis=0))
            terms = [mu.take(ante, axis=0) for ante in self._antecedents]
        else:
            terms = [
                var.fuzzify(xi, axis=0).take(ante, axis=0)
                for var, xi, ante in zip(self.inputs, x, self._antecedents, strict=True)
            ]
        alpha = terms[0]
        for term in terms[1:]:
            alpha = np.minimum(alpha, term) if self.and_op == "min" else alpha * term
        return alpha

    def strengths(self, *x: Array) -> Array:
        """Strength of every output label (B, K) for inputs x: the strongest rule concluding it."""
        alpha = self._fire(*x)
        k = len(self.output.labels)
        if alpha.shape[1] < REDUCEAT_BELOW and len(self._present) == k:
            return np.maximum.reduceat(alpha, self._starts, axis=0).T  # one call; max is exact
        s = np.zeros((k, alpha.shape[1]))
        for label, lo, hi in self._blocks:  # on long rows ~10x faster than reduceat on axis 0
            np.max(alpha[lo:hi], axis=0, out=s[label])
        return s.T

    def aggregate(self, s: Array) -> Array:
        """The aggregated output set on the grid (B, N)."""
        return np.minimum(s[:, :, None], self.out_mf).max(axis=1)

    def __call__(self, *x: Array, path: Path = "auto") -> Array:
        """Crisp output (B,) for inputs (B,) each."""
        if path in ("auto", "fast") and self.partition is not None:
            return self.partition(x)
        if path != "general" and self._fast is not None:
            area, moment = self._fast.moments(self.strengths(*x))
            return from_moments(area, moment, self._width, self.default)
        if path in ("fast", "tables"):
            raise ValueError(f"no {path} path: needs the centroid and at most 9 output labels")
        s = self.strengths(*x)
        if self.defuzz == "weighted_average":
            centres = (self.out_mf * self.w_moment).sum(-1) / (self.out_mf * self.w_area).sum(-1)
            return weighted_average(s, centres, self.default)
        return GRID_METHODS[self.defuzz](self.grid, self.aggregate(s), self.default)

    @property
    def _width(self) -> float:
        return float(self.grid[-1] - self.grid[0])
