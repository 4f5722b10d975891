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

All randomness comes from `self.rng`, so a seed fixes the whole trajectory.  The random
coefficients are drawn in blocks of updates; the update itself is one compiled call (`_move`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from fapf_core.interfaces import Array
from fapf_core.jit import kernel, maximum, minimum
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
        self._weights = np.array([self.inertia(), c1, c2])  # w, c1, c2 of the next update
        self._linear, self._gbest = p.mode == "linear", p.topology == "gbest"
        self._periodic = p.bounds == "periodic"
        vmax = p.vmax * self.span
        self._box = np.stack((self.lower, self.upper, self.span, vmax))  # (4, D), see _move
        k = p.neighbours
        self._ring = (np.arange(self.n)[:, None] + np.arange(-k, k + 1)) % self.n
        self.v: Array = np.zeros((self.n, self.dim))  # (N, D) velocities
        self.x: Array = np.empty((self.n, self.dim))  # (N, D) positions last asked
        # r1, r2 and the positions come in blocks of updates, ~32k random numbers each, drawn at
        # the first update (so that `_block` may still be changed).
        self._block = max(1, 2**15 // (2 * self.n * self.dim))
        self._random = np.empty((0, 2, self.n, self.dim), dtype=np.float32)
        self._moved = np.empty((0, self.n, self.dim))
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
        """Draw r1, r2 for each of the next `_block` updates, and room for their positions.

        r1, r2 are drawn as float32 (24-bit resolution, ample for random coefficients, and 40 %
        cheaper to draw); the stream does not depend on the block size.  Each update writes its
        positions to a fresh row of `_moved`, so an array once asked is never written again.
        """
        self._random = self.rng.random((self._block, 2, self.n, self.dim), dtype=np.float32)
        self._moved = np.empty((self._block, self.n, self.dim))
        self._used = 0

    def _propose(self) -> Array:
        if self.mem_x is None or self.mem_f is None:
            self.x = self.lower + self.span * self.rng.random((self.n, self.dim))
            return self.x
        if self._used == len(self._random):
            self._draw()
        if self._linear:
            self._weights[0] = self.inertia()
        used = self._used
        _move(
            self.x,
            self.v,
            self.mem_x,
            self.mem_f,
            self.best_i if self._gbest else -1,
            self._ring,
            self._weights,
            self._random,
            self._box,
            self._periodic,
            self._moved,
            used,
        )
        self.x = self._moved[used]
        self._used = used + 1
        return self.x


@kernel
def _ring_best(ring: Array, mem_f: Array, i: int) -> int:
    """The best personal best among particle i's ring neighbours `ring[i]` (the first of the
    lowest, as argmin)."""
    best = ring[i, 0]
    for m in range(1, ring.shape[1]):
        if mem_f[ring[i, m]] < mem_f[best]:
            best = ring[i, m]
    return best


@kernel
def _move(
    x: Array,
    v: Array,
    mem_x: Array,
    mem_f: Array,
    best_i: int,
    ring: Array,
    weights: Array,
    random: Array,
    box: Array,
    periodic: bool,
    moved: Array,
    k: int,
) -> None:
    """One update of the swarm at positions x (N, D): the new positions go to `moved[k]`, the
    velocities `v` change in place.

    `weights` holds w, c1 and c2, `random[k]` (2, N, D) r1 and r2; `box` (4, D) the lower and
    upper bounds, their span and the velocity clamp.  The neighbourhood best is member
    `best_i`, or each particle's best ring neighbour (`ring`, (N, 2k+1)) when `best_i` is -1.
    """
    n, dim = x.shape
    w, c1, c2 = weights[0], weights[1], weights[2]
    lo, hi, span, vmax = box[0], box[1], box[2], box[3]
    out = moved[k]
    for i in range(n):
        g = best_i if best_i >= 0 else _ring_best(ring, mem_f, i)
        for j in range(dim):
            here = x[i, j]
            velocity = w * v[i, j]
            velocity += np.float64(random[k, 0, i, j]) * c1 * (mem_x[i, j] - here)
            velocity += np.float64(random[k, 1, i, j]) * c2 * (mem_x[g, j] - here)
            v[i, j] = maximum(minimum(velocity, vmax[j]), -vmax[j])
            out[i, j] = here + v[i, j]
        if periodic:  # bounds in loops of their own: a branch in the loop above costs 2x
            for j in range(dim):
                out[i, j] = (out[i, j] - lo[j]) % span[j] + lo[j]
        else:
            for j in range(dim):
                clipped = maximum(minimum(out[i, j], hi[j]), lo[j])
                if out[i, j] != clipped:  # absorbing walls
                    v[i, j] = 0.0
                out[i, j] = clipped
