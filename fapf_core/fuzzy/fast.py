"""Exact fast centroid of a Mamdani output set from its label strengths, without the grid.

The aggregated set is agg(x) = max_k min(s_k, m_k(x)).  Take the labels in decreasing strength
s_1 >= s_2 >= ...; label c adds to the set above the labels A before it exactly

    min(s_c, m_c(x)) - min(s_c, h(x)),   h = min(m_c, max_{a in A} m_a)

(the part of its clipped MF not already covered; A's levels are >= s_c).  Summed over the grid
with the trapezoid weights, each such term is a piecewise-linear function of the level s_c whose
breakpoints are the grid values of m_c and h, so a precomputed table per (c, A) answers it
exactly with one linear interpolation.  An evaluation costs one look-up per label that fired
(at most four with two triangular inputs), whatever the grid size.  Valid when the output MFs
are shared by the whole batch (tables are built once, at most 2^K K of them).
"""

from __future__ import annotations

from bisect import bisect_right
from operator import itemgetter

import numpy as np

Array = np.ndarray
MAX_LABELS = 9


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
    """Table of what label c adds above a set whose MFs' maximum is `cover`."""
    xc, fc = _table(m_c, w_a, w_m)
    xh, fh = _table(np.minimum(m_c, cover), w_a, w_m)
    xp = np.union1d(xc, xh)
    fp = np.interp(xp, xc, fc.real) - np.interp(xp, xh, fh.real)
    fp = fp + 1j * (np.interp(xp, xc, fc.imag) - np.interp(xp, xh, fh.imag))
    return xp, fp


class CentroidTables:
    """Area and moment of the aggregated output set from label strengths.

    Tables are built lazily, the first time a (label, labels above) pair is needed, and packed
    into one array (offset 2 per table) so that a whole batch is answered by one `np.interp`.
    """

    def __init__(self, mf_grid: Array, w_a: Array, w_m: Array) -> None:
        k, n = mf_grid.shape
        if k > MAX_LABELS:
            raise ValueError(f"fast centroid supports at most {MAX_LABELS} output labels, got {k}")
        self.k, self.mf, self.w_a, self.w_m = k, mf_grid, w_a, w_m
        self.cover = np.zeros((2**k, n))
        for mask in range(1, 2**k):
            low = (mask & -mask).bit_length() - 1
            self.cover[mask] = np.maximum(self.cover[mask & (mask - 1)], mf_grid[low])
        self.slot_of = np.full(k * 2**k, -1)  # key -> position in the packed table
        self._xps: list[Array] = []
        self._fps: list[Array] = []
        self.xp = self.fp = np.zeros(0)
        self._lists: dict[int, tuple[list[float], list[float], list[float]]] = {}

    def _build(self, keys: list[int]) -> None:
        """Append the tables of new keys and repack (rare: only while new label sets appear)."""
        for key in keys:
            c, above = key >> self.k, key & (2**self.k - 1)
            xp, fp = _increment(self.mf[c], self.cover[above], self.w_a, self.w_m)
            self.slot_of[key] = len(self._xps)
            self._xps.append(xp)
            self._fps.append(fp)
        self.xp = np.concatenate([2.0 * i + xp for i, xp in enumerate(self._xps)])
        self.fp = np.concatenate(self._fps)

    def moments(self, strengths: Array) -> tuple[Array, Array]:
        """Area and first moment (B,) for strengths (B, K)."""
        n = int((strengths > 0).sum(axis=1).max(initial=0))
        if n == 0:
            zero = np.zeros(strengths.shape[0])
            return zero, zero.copy()
        idx = np.argsort(-strengths, axis=1, kind="stable")[:, :n]
        s = np.take_along_axis(strengths, idx, axis=1)
        bits = np.left_shift(1, idx)
        slots = self.slot_of[(idx << self.k) + np.cumsum(bits, axis=1) - bits]
        if slots.min() < 0:
            keys = (idx << self.k) + np.cumsum(bits, axis=1) - bits
            self._build(np.unique(keys[slots < 0]).tolist())
            slots = self.slot_of[keys]
        fm = np.interp(2.0 * slots + s, self.xp, self.fp)
        return fm.real.sum(axis=1), fm.imag.sum(axis=1)

    def _list(self, key: int) -> tuple[list[float], list[float], list[float]]:
        if key not in self._lists:
            if self.slot_of[key] < 0:
                self._build([key])
            xp, fp = self._xps[self.slot_of[key]], self._fps[self.slot_of[key]]
            self._lists[key] = (xp.tolist(), fp.real.tolist(), fp.imag.tolist())
        return self._lists[key]

    def moments_scalar(self, strengths: dict[int, float]) -> tuple[float, float]:
        """Area and first moment for one evaluation, {label index: strength > 0}."""
        area = moment = 0.0
        above = 0
        lists, k = self._lists, self.k
        for c, s in sorted(strengths.items(), key=itemgetter(1), reverse=True):
            key = (c << k) + above
            xp, fa, fm = lists[key] if key in lists else self._list(key)
            j = min(bisect_right(xp, s), len(xp) - 1)
            lo = xp[j - 1]
            t = (s - lo) / (xp[j] - lo) if xp[j] > lo else 0.0
            area += fa[j - 1] + t * (fa[j] - fa[j - 1])
            moment += fm[j - 1] + t * (fm[j] - fm[j - 1])
            above |= 1 << c
        return area, moment
