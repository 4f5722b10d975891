"""Bookkeeping shared by the built-in population optimisers (PSO, DE): memory, best, budget.

Both algorithms keep one *memory* row per member (PSO: the personal best; DE: the population
member) and replace it greedily when the member's new point is better.  That update, the
best-so-far, the convergence history and the stop rules are the same, so they live here, in the
public `ask`/`tell` (nevergrad's split): a subclass writes only `_propose()`, the next (N, D)
batch of points, row i belonging to member i.

Protocol: `ask()` returns the batch to evaluate (calling it again before `tell` returns the same
batch); `tell(x, fitness)` reports the fitness (N,) of that batch, lower is better.  NaN fitness
counts as worse than anything.  The optimiser never writes to an array after `ask` returned it,
so a caller may keep it; a caller may also repair points (in place or in a copy) and tell those:
the memory keeps the points told.  (The array is not made read-only: that costs 5 % here.)
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np

from fapf_core.errors import ConfigError
from fapf_core.interfaces import Array, Optimizer, OptimizeResult
from fapf_core.jit import kernel
from fapf_core.params import Params, param


class BudgetParams(Params):
    """Budget and stop rules common to the population optimisers."""

    iterations: int = param(
        100, lo=1, hi=10_000_000, description="budget: number of batches told (ask/tell rounds)"
    )
    patience: int = param(
        0,
        lo=0,
        hi=10_000_000,
        description="stop with reason 'tolerance' after this many iterations in a row without "
        "the best fitness improving by more than ftol; 0 never stops early",
    )
    ftol: float = param(
        0.0, lo=0.0, description="smallest decrease of the best fitness that counts as improvement"
    )


class PopulationOptimizer(Optimizer):
    """Ask/tell bookkeeping over a population whose size is the `size_field` parameter."""

    params: BudgetParams  # the validated settings (narrowed from Params for type checkers)

    size_field: ClassVar[str]

    def __init__(
        self,
        lower: Sequence[float],
        upper: Sequence[float],
        params: Any = None,
        *,
        seed: int | None = None,
    ) -> None:
        super().__init__(lower, upper, params, seed=seed)
        if self.lower.ndim != 1:
            raise ValueError(f"{self.name}: lower and upper must be 1-D, got {self.lower.shape}")
        self.n: int = getattr(self.params, self.size_field)
        self.dim: int = self.lower.size
        self.span: Array = self.upper - self.lower
        self.iterations = 0
        self.evaluations = 0
        self.history: list[tuple[float, float]] = []
        self.mem_x: Array | None = None  # (N, D) best point of each member
        self.mem_f: Array | None = None  # (N,) its fitness
        self.best_i = 0  # index of the best member
        self.best_f = np.inf  # its fitness
        self._stale = 0
        self._stop: str | None = None
        self._pending: Array | None = None
        self._ones = np.ones(self.n)
        self._setup()

    def _setup(self) -> None:  # noqa: B027 - optional: most settings need no derived state
        """Check the algorithm's own settings and precompute what it needs (after __init__)."""

    def refuse(self, field: str, reason: str) -> ConfigError:
        """A ConfigError naming this plugin and `field`, for checks across parameters."""
        return ConfigError(self.name, field, reason)

    @abstractmethod
    def _propose(self) -> Array:
        """The next batch (N, D) inside the box; `mem_x` is None before the first tell."""

    def ask(self) -> Array:
        """Points to evaluate next, shape (N, D), always inside [lower, upper]."""
        if self._pending is None:
            self._pending = self._propose()
        return self._pending

    def tell(self, x: Array, fitness: Array) -> None:
        """Report the fitness (N,) of the batch from the last `ask` (lower is better)."""
        pending = self._pending
        if pending is None:
            raise RuntimeError(f"{self.name}: tell() called without a pending ask()")
        f = np.asarray(fitness, dtype=float)
        if f.shape != (self.n,):
            raise ValueError(f"{self.name}: fitness must have shape ({self.n},), got {f.shape}")
        if x is not pending:
            x = np.asarray(x, dtype=float)
            if x.shape != pending.shape:
                raise ValueError(f"{self.name}: x must have shape {pending.shape}, got {x.shape}")
        self._pending = None
        if self.mem_x is None or self.mem_f is None:
            self.mem_x, self.mem_f = np.array(x, dtype=float), np.full(self.n, np.inf)
        self.best_i = i = _remember(x, f, self.mem_x, self.mem_f)
        best = float(self.mem_f[i])
        self._stale = 0 if best < self.best_f - self.params.ftol else self._stale + 1
        self.best_f = best
        self.history.append((best, float(f.dot(self._ones)) / self.n))  # dot: 2x faster than sum
        self.iterations += 1
        self.evaluations += self.n
        if self.iterations >= self.params.iterations:
            self._stop = "budget"
        elif 0 < self.params.patience <= self._stale:
            self._stop = "tolerance"

    @property
    def stop_reason(self) -> str | None:
        """'budget' after `iterations` tells, 'tolerance' when `patience` ran out, else None."""
        return self._stop

    def result(self) -> OptimizeResult:
        """The best point so far; reason is 'running' while budget remains."""
        if self.mem_x is None or self.mem_f is None:
            raise RuntimeError(f"{self.name}: no result before the first tell()")
        return OptimizeResult(
            x=self.mem_x[self.best_i].copy(),
            fun=self.best_f,
            evaluations=self.evaluations,
            iterations=self.iterations,
            reason=self._stop or "running",
            history=list(self.history),
        )


@kernel
def _remember(x: Array, f: Array, mem_x: Array, mem_f: Array) -> int:
    """Replace each member's memory (`mem_x` (N, D), `mem_f` (N,)) by its new point x (N, D)
    where its fitness f (N,) is lower (NaN never is); return the index of the best member, the
    first of the lowest (as argmin)."""
    best = 0
    for i in range(len(f)):
        if f[i] < mem_f[i]:
            mem_f[i] = f[i]
            mem_x[i] = x[i]
        if mem_f[i] < mem_f[best]:
            best = i
    return best


def minimize(optimizer: Optimizer, fun: Callable[[Array], Array]) -> OptimizeResult:
    """Run ask/tell until the optimiser stops; `fun` maps (N, D) points to (N,) fitness."""
    while optimizer.stop_reason is None:
        x = optimizer.ask()
        optimizer.tell(x, fun(x))
    return optimizer.result()
