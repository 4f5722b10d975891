"""Differential evolution, ask/tell, batch-first: `ask` returns one trial vector per member.

Storn & Price (1997).  For each member i of the population (the optimiser's memory)::

    mutant  = base + F (x_r1 - x_r2)                 base = x_r0 ('rand1bin') or x_best ('best1bin')
    trial_j = mutant_j if U_j < CR or j == j_rand else x_ij          (binomial crossover)

and `tell` replaces member i by its trial when the trial is strictly better (greedy one-to-one
selection, the same update as PSO's personal best, in `_base`).  r0, r1, r2 are distinct and
differ from i.  F is drawn per generation from U(f_min, f_max) ("dither", Das et al.
2005, as scipy does by default); set f_min = f_max for a constant F.

The initial population is a Latin hypercube over the box (one point per stratum and dimension),
as in scipy's `differential_evolution`.  scipy's implementation is not ask/tell (it calls the
objective itself), hence this one.

Bound handling: a trial component outside [lower, upper] is put halfway between the parent's
component and the bound it crossed ("midpoint target", Price et al. 2005), which keeps trials
inside the box without piling them up on the bounds as clipping does.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from fapf_core.interfaces import Array
from fapf_core.jit import kernel
from fapf_core.params import param

from ._base import BudgetParams, PopulationOptimizer


class DEParams(BudgetParams):
    """Settings of differential evolution (not tunable: they configure the tuner itself)."""

    population_size: int = param(30, lo=4, hi=100_000, description="number of members N (>= 4)")
    strategy: Literal["best1bin", "rand1bin"] = param(
        "best1bin",
        description="base vector: the best member (fast, greedy) or a random one (explores more)",
    )
    f_min: float = param(0.5, lo=0.0, hi=2.0, description="differential weight F, lower end")
    f_max: float = param(1.0, lo=0.0, hi=2.0, description="differential weight F, upper end")
    crossover: float = param(0.7, lo=0.0, hi=1.0, description="crossover probability CR")


class DE(PopulationOptimizer):
    """DE/best/1/bin or DE/rand/1/bin with dithered F and midpoint bound handling."""

    params: DEParams  # the validated settings (narrowed from Params for type checkers)

    name = "de"
    summary = "Differential evolution (best1bin or rand1bin, dithered F), batch ask/tell"
    Params = DEParams
    size_field = "population_size"

    def _setup(self) -> None:
        if self.params.f_min > self.params.f_max:
            raise self.refuse(
                "f_min", f"f_min = {self.params.f_min} exceeds f_max = {self.params.f_max}"
            )
        self._box = np.stack((self.lower, self.upper))

    def _latin_hypercube(self) -> Array:
        strata = self.rng.permuted(np.tile(np.arange(self.n), (self.dim, 1)), axis=1).T
        return self.lower + self.span * (strata + self.rng.random((self.n, self.dim))) / self.n

    def _propose(self) -> Array:
        if self.mem_x is None:
            return self._latin_hypercube()
        p, rng = self.params, self.rng
        keys = rng.random((self.n, self.n))  # donors: the 3 lowest keys of a row but its own
        weight = rng.uniform(p.f_min, p.f_max)
        crossing = rng.random((self.n, self.dim))
        forced = rng.integers(self.dim, size=self.n)
        base = self.best_i if p.strategy == "best1bin" else -1
        return _trials(self.mem_x, base, keys, weight, crossing, p.crossover, forced, self._box)


@kernel
def _donors(keys: Array, i: int) -> tuple[int, int, int]:
    """Member i's donors r0, r1, r2: the indices of the three lowest keys (N,) but its own, in
    increasing order of key (as argsort)."""
    r0 = r1 = r2 = -1
    k0 = k1 = k2 = np.inf
    for m in range(len(keys)):
        if m == i:
            continue
        k = keys[m]
        if k < k0:
            r0, r1, r2, k0, k1, k2 = m, r0, r1, k, k0, k1
        elif k < k1:
            r1, r2, k1, k2 = m, r1, k, k1
        elif k < k2:
            r2, k2 = m, k
    return r0, r1, r2


@kernel
def _trials(
    pop: Array,
    base: int,
    keys: Array,
    weight: float,
    crossing: Array,
    crossover: float,
    forced: Array,
    box: Array,
) -> Array:
    """The trial vectors (N, D) of population `pop` (N, D): mutants of member `base` (-1: of
    each member's donor r0) by `weight`, crossed where `crossing` (N, D) < `crossover` and at
    the `forced` (N,) component, bounded by `box` (2, D: lower, upper)."""
    n, dim = pop.shape
    out = np.empty((n, dim))
    for i in range(n):
        r0, r1, r2 = _donors(keys[i], i)
        b = base if base >= 0 else r0
        for j in range(dim):
            parent = pop[i, j]
            trial = parent
            if crossing[i, j] < crossover or j == forced[i]:
                trial = pop[b, j] + weight * (pop[r1, j] - pop[r2, j])
            if trial < box[0, j]:
                trial = (box[0, j] + parent) / 2
            if trial > box[1, j]:
                trial = (box[1, j] + parent) / 2
            out[i, j] = trial
    return out
