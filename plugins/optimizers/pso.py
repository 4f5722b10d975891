"""Particle swarm optimisation, ask/tell, batch-first: `ask` returns the whole swarm (N, D).

Velocity and position update of particle i (Kennedy & Eberhart 1995; Shi & Eberhart 1998)::

    v <- w v + c1 r1 (p_i - x) + c2 r2 (g_i - x),   x <- x + v

with r1, r2 ~ U(0, 1) per component, p_i the particle's personal best and g_i the best personal
best of its neighbourhood: the whole swarm ('gbest') or the particle and its `neighbours` index
neighbours on each side of a ring ('ring', lbest; Kennedy & Mendes 2002, slower to converge but
less prone to premature convergence on multimodal functions).

Coefficients (`mode`):
  * 'constriction' (default): Clerc & Kennedy (2002) constriction factor chi = 0.729 with
    phi1 = phi2 = 2.05, i.e. w = 0.729 and c1 = c2 = 1.49445 (w_start, w_end, c1, c2 are then
    ignored).  The best-known general-purpose setting (Bratton & Kennedy 2007).
  * 'constant': w = w_start with c1, c2.
  * 'linear': w falls linearly from w_start (first update) to w_end (last update).

Velocity clamping: |v_d| <= vmax * (upper_d - lower_d).  Initial velocities are zero
(Engelbrecht 2012: random initial velocities mainly push particles out of the box) and initial
positions uniform in the box.

Bound handling (`bounds`), so that every point asked is inside the box:
  * 'absorb' (default), "absorbing walls" (Robinson & Rahmat-Samii 2004): a component that
    leaves [lower, upper] is clipped to the bound and its velocity set to zero; the particle's
    next move is decided by its attractors alone.  Right for tuning, where the best gain often
    sits on a bound.
  * 'periodic': the box is a torus, a particle leaving one side re-enters at the other
    (pyswarms' default).  More exploration on multimodal test functions, meaningless for most
    physical parameters; offered mainly to compare like with like.

All randomness comes from `self.rng`, so a seed fixes the whole trajectory.  An iteration costs
about a dozen numpy calls on (N, D) arrays, and nothing loops over particles in Python.  On a
30 x 30 swarm a call costs more than its arithmetic, so the three terms of the velocity are
stacked and scaled by (w, c1 r1, c2 r2) in one call.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from fapf_core.interfaces import Array
from fapf_core.params import param

from ._base import BudgetParams, PopulationOptimizer

CHI = 0.729  # Clerc's constriction factor for phi = 4.1
C_CONSTRICTION = 1.49445  # chi * 2.05


class PSOParams(BudgetParams):
    """Settings of the particle swarm (not tunable: they configure the tuner itself)."""

    swarm_size: int = param(30, lo=2, hi=100_000, description="number of particles N")
    topology: Literal["gbest", "ring"] = param(
        "gbest", description="neighbourhood: the whole swarm ('gbest') or an index ring ('ring')"
    )
    neighbours: int = param(
        1,
        lo=1,
        hi=50_000,
        description="ring topology: neighbours on each side (neighbourhood of 2k+1 particles)",
    )
    mode: Literal["constriction", "constant", "linear"] = param(
        "constriction",
        description="coefficients: Clerc's constriction (chi=0.729, c1=c2=1.49445), constant "
        "inertia w_start, or inertia falling linearly from w_start to w_end",
    )
    w_start: float = param(
        0.9,
        lo=0.0,
        hi=1.5,
        description="inertia weight: the start of 'linear', or the constant one (for 'constant' "
        "pick about 0.6-0.73 with c1=c2=1.49445: 0.9 keeps the swarm from converging)",
    )
    w_end: float = param(0.4, lo=0.0, hi=1.5, description="inertia weight at the end ('linear')")
    c1: float = param(1.49445, lo=0.0, hi=4.0, description="cognitive (personal best) coefficient")
    c2: float = param(1.49445, lo=0.0, hi=4.0, description="social (neighbourhood) coefficient")
    bounds: Literal["absorb", "periodic"] = param(
        "absorb", description="leaving the box: clip and stop ('absorb') or wrap ('periodic')"
    )
    vmax: float = param(
        0.5,
        lo=0.001,
        hi=1e6,
        description="velocity clamp as a fraction of each bound's range (1e6: practically none)",
    )


class PSO(PopulationOptimizer):
    """Global-best or ring particle swarm with inertia or constriction, clamped, bounded."""

    params: PSOParams  # the validated settings (narrowed from Params for type checkers)

    name = "pso"
    summary = "Particle swarm (gbest or ring; inertia or constriction), batch ask/tell"
    Params = PSOParams
    size_field = "swarm_size"

    def _setup(self) -> None:
        p = self.params
        if p.topology == "ring" and 2 * p.neighbours + 1 > self.n:
            raise self.refuse(
                "neighbours",
                f"a ring of {self.n} particles has room for at most {(self.n - 1) // 2} "
                f"neighbours per side, got {p.neighbours}; use topology='gbest' instead",
            )
        c1, c2 = (C_CONSTRICTION,) * 2 if p.mode == "constriction" else (p.c1, p.c2)
        self._c = np.array([c1, c2]).reshape(2, 1, 1)
        shape = (self.n, self.dim)
        # Bounds as full (N, D) arrays: broadcasting a (D,) row costs as much as the op itself.
        self._lo, self._hi = (np.tile(b, (self.n, 1)) for b in (self.lower, self.upper))
        self._span = self._hi - self._lo
        self._vmax = np.tile(p.vmax * self.span, (self.n, 1))
        self._vmin = -self._vmax
        k = p.neighbours
        self._ring = (np.arange(self.n)[:, None] + np.arange(-k, k + 1)) % self.n
        self._rows = np.arange(self.n)
        self._terms = np.zeros((3, *shape))  # v, p_i - x, g_i - x: times (w, c1 r1, c2 r2)
        self.v: Array = self._terms[0]  # (N, D) velocities
        self.x: Array = np.empty(shape)  # (N, D) positions last asked
        self._g = np.empty(shape)  # the global best, repeated per particle
        # The coefficients come in blocks of updates, ~32k random numbers each, allocated at the
        # first draw (so that `_block` may still be changed).
        self._block = max(1, 2**15 // (2 * self.n * self.dim))
        self._coefficients = np.empty((0, 3, *shape))
        self._used = 0

    def inertia(self, iteration: int | None = None) -> float:
        """The inertia weight of the update made at `iteration` (default: the current one); chi
        in constriction mode."""
        p = self.params
        if p.mode == "constriction":
            return CHI
        if p.mode == "constant":
            return p.w_start
        t = self.iterations if iteration is None else iteration
        frac = (t - 1) / max(p.iterations - 2, 1)
        return p.w_start + (p.w_end - p.w_start) * min(frac, 1.0)

    def _draw(self) -> None:
        """Refill the block: w, c1 r1 and c2 r2 for each of the next `_block` updates.

        r1, r2 are drawn as float32 (24-bit resolution, ample for random coefficients, and 40 %
        cheaper to draw); the stream does not depend on the block size.
        """
        if len(self._coefficients) != self._block:
            self._coefficients = np.empty((self._block, 3, self.n, self.dim))
            self._coefficients[:, 0] = self.inertia()
        block = self._coefficients
        if self.params.mode == "linear":  # w changes with every update
            t = self.iterations
            block[:, 0] = np.reshape([self.inertia(t + i) for i in range(len(block))], (-1, 1, 1))
        r = self.rng.random((len(block), 2, self.n, self.dim), dtype=np.float32)
        np.multiply(r, self._c, out=block[:, 1:])
        self._used = 0

    def neighbourhood_best(self) -> Array:
        """g: the best personal best seen by each particle, (N, D)."""
        assert self.mem_x is not None and self.mem_f is not None
        if self.params.topology == "gbest":
            self._g[...] = self.mem_x[self.best_i]  # a full array: cheaper than broadcasting
            return self._g
        ring = self._ring  # take: 2.5x faster than indexing with an array
        return self.mem_x.take(ring[self._rows, self.mem_f[ring].argmin(axis=1)], axis=0)

    def _propose(self) -> Array:
        if self.mem_x is None:
            self.x = self.lower + self.span * self.rng.random((self.n, self.dim))
            return self.x
        if self._used == len(self._coefficients):
            self._draw()
        coefficients = self._coefficients[self._used]
        self._used += 1
        terms, v, x = self._terms, self.v, self.x
        np.subtract(self.mem_x, x, out=terms[1])
        np.subtract(self.neighbourhood_best(), x, out=terms[2])
        terms *= coefficients  # w v, c1 r1 (p_i - x), c2 r2 (g_i - x)
        v += terms[1]
        v += terms[2]
        np.minimum(v, self._vmax, out=v)
        np.maximum(v, self._vmin, out=v)
        moved = x + v
        if self.params.bounds == "periodic":
            moved -= self._lo
            np.mod(moved, self._span, out=moved)
            moved += self._lo
            self.x = moved
            return moved
        x_new = np.minimum(moved, self._hi)
        np.maximum(x_new, self._lo, out=x_new)
        v[moved != x_new] = 0.0  # absorbing walls
        self.x = x_new
        return x_new
