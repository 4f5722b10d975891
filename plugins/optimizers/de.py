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
        self._rows = np.arange(self.n)

    def _latin_hypercube(self) -> Array:
        strata = self.rng.permuted(np.tile(np.arange(self.n), (self.dim, 1)), axis=1).T
        return self.lower + self.span * (strata + self.rng.random((self.n, self.dim))) / self.n

    def _donors(self) -> Array:
        """(N, 3) indices r0, r1, r2: distinct within a row and never the row's own index."""
        keys = self.rng.random((self.n, self.n))
        keys[self._rows, self._rows] = 2.0  # sorts last: never picked
        return np.argsort(keys, axis=1)[:, :3]

    def _propose(self) -> Array:
        if self.mem_x is None:
            return self._latin_hypercube()
        pop, p = self.mem_x, self.params
        r = self._donors()
        base = pop[self.best_i] if p.strategy == "best1bin" else pop[r[:, 0]]
        weight = self.rng.uniform(p.f_min, p.f_max)
        mutant = base + weight * (pop[r[:, 1]] - pop[r[:, 2]])
        cross = self.rng.random((self.n, self.dim)) < p.crossover
        cross[self._rows, self.rng.integers(self.dim, size=self.n)] = True
        trial = np.where(cross, mutant, pop)
        trial = np.where(trial < self.lower, (self.lower + pop) / 2, trial)
        return np.where(trial > self.upper, (self.upper + pop) / 2, trial)
