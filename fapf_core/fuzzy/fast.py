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
Levels and breakpoints are therefore rounded to whole multiples of 2^-30 (about 1e-9 of the
unit level range) and counted in those units, and tables are 2^31 units apart; every position
is then an integer below 2^51, exact in float64, and the interpolation sees the same
differences wherever the table is.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray
MAX_LABELS = 9
UNITS = 2.0**30  # positions per unit of level
SPAN = 2.0 * UNITS  # positions per table: levels lie in [0, 1]
MAX_TABLES = 2**20  # keeps every position exact: 20 + 31 bits < 53


def level_tables(g: Array, w_a: Array, w_m: Array) -> tuple[Array, Array]:
    """Per row of g (M, N): breakpoints in units (M, N + 2) and values area + 1j*moment of
    sum_x w(x) min(level, g(x)); it is linear between consecutive sorted values of g."""
    order = np.argsort(g, axis=1, kind="stable")
    v = np.take_along_axis(g, order, axis=1)
    zero, values = np.zeros((len(g), 1)), []
    for w in (w_a[order], w_m[order]):
        upto = np.cumsum(w * v, axis=1)  # left to right: the same order for every row
        below = np.hstack((zero, upto[:, :-1]))
        tail = np.cumsum(w[:, ::-1], axis=1)[:, ::-1]
        values.append(np.hstack((zero, below + v * tail, upto[:, -1:])))
    xp = np.hstack((zero, v, np.ones_like(zero)))  # memberships are at most 1
    # in units; a positive value stays off 0, so that level 0 reads exactly 0 (nothing fired)
    return np.maximum(np.rint(xp * UNITS), np.ceil(xp)), values[0] + 1j * values[1]


def _increments(m_c: Array, cover: Array, w_a: Array, w_m: Array) -> tuple[Array, Array]:
    """Per row: the table of what label c adds above a set whose MFs' maximum is `cover`.

    Both tables are read at the union of their breakpoints (repeats are harmless to np.interp),
    row by row in one call: rows SPAN apart, an exact shift, so a row's values never depend on
    which other rows were built with it.
    """
    xc, fc = level_tables(m_c, w_a, w_m)
    xh, fh = level_tables(np.minimum(m_c, cover), w_a, w_m)
    xp = np.sort(np.hstack((xc, xh)), axis=1)
    rows = SPAN * np.arange(len(xp))[:, None]
    inc = np.interp(xp + rows, (xc + rows).ravel(), fc.ravel())
    return xp, inc - np.interp(xp + rows, (xh + rows).ravel(), fh.ravel())


class CentroidTables:
    """Area and moment of the aggregated output set from label strengths, for groups of MFs.

    `mf_grids` (G, K, N) are G sets of K output MFs sampled on the grid and `group` (P,) says
    which set each item uses (P = 1: one set for the whole batch).  Tables are built lazily,
    the first time a (group, label, labels above) triple is needed, and packed into one array.
    """

    def __init__(self, mf_grids: Array, group: Array, w_a: Array, w_m: Array) -> None:
        g, k, _ = mf_grids.shape
        if k > MAX_LABELS:
            raise ValueError(f"fast centroid supports at most {MAX_LABELS} output labels, got {k}")
        self.k, self.mfs, self.w_a, self.w_m = k, mf_grids, w_a, w_m
        self.base = group[:, None] * (k << k)  # (P, 1): first key of each item's group
        self.offset_of = np.full(g * (k << k), -1.0)  # key -> first position, -1 if unbuilt
        self.xp = self.fp = np.zeros(0)
        self.tables = 0

    def _build(self, keys: Array) -> None:
        """Append the tables of new group keys (only while new label sets appear)."""
        if self.tables + len(keys) > MAX_TABLES:
            raise ValueError(f"fast centroid: more than {MAX_TABLES} tables")
        group, key = np.divmod(keys, self.k << self.k)
        label, above = key >> self.k, key & ((1 << self.k) - 1)
        cover = np.zeros((len(keys), self.mfs.shape[2]))
        for i in range(self.k):
            on = (above >> i & 1).astype(bool)
            cover[on] = np.maximum(cover[on], self.mfs[group[on], i])
        xp, fp = _increments(self.mfs[group, label], cover, self.w_a, self.w_m)
        start = SPAN * np.arange(self.tables, self.tables + len(keys))
        self.offset_of[keys] = start
        self.xp = np.concatenate((self.xp, (xp + start[:, None]).ravel()))
        self.fp = np.concatenate((self.fp, fp.ravel()))
        self.tables += len(keys)

    def moments(self, strengths: Array) -> tuple[Array, Array]:
        """Area and first moment (B,) for strengths (B, K).

        Only the labels that fired are looked up (as many columns as the item with the most);
        an unfired label adds exactly zero, so an item's sums do not depend on the others.
        """
        negated = -strengths
        idx = np.argsort(negated, axis=1, kind="stable")
        ranked = np.sort(negated, axis=1)  # minus the levels, strongest first
        n = np.count_nonzero(ranked.min(axis=0))  # columns where some item has fired
        if n == 0:
            zero = np.zeros(strengths.shape[0])
            return zero, zero
        idx = idx[:, :n]
        bits = np.left_shift(1, idx)
        keys = (idx << self.k) - bits
        keys += np.add.accumulate(bits, axis=1)  # + the labels above: their bits
        keys += self.base
        offset = self.offset_of.take(keys)
        if offset.min() < 0:
            self._build(np.unique(keys[offset < 0]))
            offset = self.offset_of.take(keys)
        position = np.rint(ranked[:, :n] * -UNITS)
        position += offset
        fm = np.interp(position, self.xp, self.fp)
        # accumulate adds left to right for every item; a sum's order may change with the layout
        total = np.add.accumulate(fm, axis=1)[:, -1]
        return total.real, total.imag
