"""Fast centroid of a Mamdani output set from its label strengths, without the grid.

The aggregated set is agg(x) = max_k min(s_k, m_k(x)).  Take the labels in decreasing strength
s_1 >= s_2 >= ...; label c adds to the set above the labels A before it exactly

    min(s_c, m_c(x)) - min(s_c, h(x)),   h = min(m_c, max_{a in A} m_a)

(the part of its clipped MF not already covered; A's levels are >= s_c).  Summed over the grid
with the trapezoid weights, each such term is a piecewise-linear function of the level s_c whose
breakpoints are the grid values of m_c and h, so a table per (c, A) answers it with one linear
interpolation.  An evaluation costs one look-up per label that fired (at most four with two
triangular inputs), whatever the grid size.

Output MFs may differ per batch item: each distinct set of output MFs is a *group* with its own
tables, and all tables sit in one packed array so that a whole batch is one `np.interp`.

Batch invariance: an item's result must not depend on where its tables sit in the packed array.
Levels and breakpoints are therefore rounded to multiples of QUANTUM (2^-30, about 1e-9 of the
unit level range) and tables are offset by whole multiples of 2; every offset position is then
exact in float64 and the interpolation sees the same differences wherever the table is.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray
MAX_LABELS = 9
QUANTUM = 2.0**-30
SPAN = 2.0  # packed positions per table: levels lie in [0, 1]
MAX_TABLES = 2**20  # keeps slot * SPAN + level exact: 21 + 30 bits < 53


def _table(g: Array, w_a: Array, w_m: Array) -> tuple[Array, Array]:
    """Breakpoints (levels) and values area + 1j*moment of sum_x w(x) min(level, g(x))."""
    order = np.argsort(g, kind="stable")
    v = g[order]
    values = []
    for w in (w_a[order], w_m[order]):
        below = np.concatenate(([0.0], np.cumsum(w * v)[:-1]))
        tail = np.cumsum(w[::-1])[::-1]
        values.append(np.concatenate(([0.0], below + v * tail, [float(w @ v)])))
    xp = np.concatenate(([0.0], v, [max(1.0, float(v[-1]))]))
    return xp, values[0] + 1j * values[1]


def _increment(m_c: Array, cover: Array, w_a: Array, w_m: Array) -> tuple[Array, Array]:
    """Table of what label c adds above a set whose MFs' maximum is `cover`, on quantised levels."""
    xc, fc = _table(m_c, w_a, w_m)
    xh, fh = _table(np.minimum(m_c, cover), w_a, w_m)
    xp = np.unique(np.round(np.union1d(xc, xh) / QUANTUM) * QUANTUM)
    fp = np.interp(xp, xc, fc.real) - np.interp(xp, xh, fh.real)
    fp = fp + 1j * (np.interp(xp, xc, fc.imag) - np.interp(xp, xh, fh.imag))
    return xp, fp


class CentroidTables:
    """Area and moment of the aggregated output set from label strengths, for groups of MFs.

    `add_groups(mf_grids)` registers sets of K output MFs sampled on the grid (G, K, N); group g
    is the g-th set registered.  Tables are built lazily, the first time a (group, label, labels
    above) triple is needed, and packed into one array.
    """

    def __init__(self, k: int, w_a: Array, w_m: Array) -> None:
        if k > MAX_LABELS:
            raise ValueError(f"fast centroid supports at most {MAX_LABELS} output labels, got {k}")
        self.k, self.w_a, self.w_m = k, w_a, w_m
        self.mfs: list[Array] = []
        self.offset_of = np.zeros((0, k << k))  # (group, key) -> packed position, -1 if unbuilt
        self._xps: list[Array] = []
        self._fps: list[Array] = []
        self.xp = self.fp = np.zeros(0)

    def add_groups(self, mf_grids: Array) -> None:
        """Register the output MFs (G, K, N) of G more groups."""
        if mf_grids.ndim != 3 or mf_grids.shape[1] != self.k:
            raise ValueError(f"expected (G, {self.k}, N) output MFs, got {mf_grids.shape}")
        self.mfs.extend(mf_grids)
        unbuilt = np.full((len(mf_grids), self.k << self.k), -1.0)
        self.offset_of = np.vstack((self.offset_of, unbuilt))

    def _build(self, pairs: Array) -> None:
        """Append the tables of new (group, key) pairs and repack (only while new ones appear)."""
        if len(self._xps) + len(pairs) > MAX_TABLES:
            raise ValueError(f"fast centroid: more than {MAX_TABLES} tables")
        for group, key in pairs.tolist():
            mf = self.mfs[group]
            c, above = key >> self.k, key & ((1 << self.k) - 1)
            bits = [i for i in range(self.k) if above >> i & 1]
            cover = mf[bits].max(axis=0) if bits else np.zeros(mf.shape[1])
            xp, fp = _increment(mf[c], cover, self.w_a, self.w_m)
            self.offset_of[group, key] = SPAN * len(self._xps)
            self._xps.append(xp)
            self._fps.append(fp)
        self.xp = np.concatenate([SPAN * i + xp for i, xp in enumerate(self._xps)])
        self.fp = np.concatenate(self._fps)

    def moments(self, strengths: Array, group: Array) -> tuple[Array, Array]:
        """Area and first moment (B,) for strengths (B, K) of items in groups (B,).

        Only the labels that fired are looked up (as many columns as the item with the most);
        an unfired label adds exactly zero, so an item's sums do not depend on the others.
        """
        n = int((strengths > 0).sum(axis=1).max(initial=0))
        b = strengths.shape[0]
        if n == 0:
            return np.zeros(b), np.zeros(b)
        idx = np.argsort(-strengths, axis=1, kind="stable")[:, :n]
        level = np.take_along_axis(strengths, idx, axis=1)
        bits = np.left_shift(1, idx)
        keys = (idx << self.k) + np.cumsum(bits, axis=1) - bits
        offset = self.offset_of[group[:, None], keys]
        if offset.min() < 0:
            pairs = np.stack(np.broadcast_arrays(group[:, None], keys), axis=-1)[offset < 0]
            self._build(np.unique(pairs, axis=0))
            offset = self.offset_of[group[:, None], keys]
        level = np.round(level / QUANTUM) * QUANTUM
        fm = np.interp(offset + level, self.xp, self.fp)
        total = fm[:, 0].copy()
        for j in range(1, n):  # column by column: a fixed order of additions for every item
            total += fm[:, j]
        return total.real, total.imag
