"""Fast centroid for inputs whose labels partition the universe, with the min AND: one compiled
call per evaluation of a batch, a few table look-ups per item, whatever the grid or the rules.

The labels of an input *partition* its universe when they are triangles or trapezoids in order,
each label's falling edge the next one's rising edge, the first label 1 at lo and the last at hi
(so memberships sum to 1 and at most two are nonzero).  Each x then lies in a *half-cell*: a
dominant label, with membership 1 - l, and at most one other label, with membership l <= 1/2
(its *level*).  With the min AND a rule fires above t exactly when each of its labels does, so
the aggregated set above t is made of the output labels S(t) of the rules whose labels all lie
above t.  Below t = 1/2 an input keeps both labels while t < l_j, above 1/2 only the dominant
one while t < 1 - l_j.  Integrating over t, with inclusion-exclusion over the inputs that keep
both labels, the area (and the first moment, with the other weights) is

    sum over nonempty input subsets T of  Psi_T(min_{j in T} l_j),

    Psi_T(l) = sum_{U subset of T} (-1)^|T - U| G_{S_U}(l) + (-1)^(|T| + 1) G_{S_0}(1 - l),

where S_U are the output labels of the rules whose inputs in U take either of their two labels
and the others their dominant one (S_0: the dominant labels only), and
G_S(l) = sum_x w(x) min(l, max_{k in S} m_k(x)) is piecewise linear in l (fast.level_tables).
Two inputs: three look-ups per item, at l_1, l_2 and min(l_1, l_2).

Evaluation is linear interpolation (np.interp's arithmetic, bit for bit) in tables packed side
by side, in a kernel (`partition_value`, one item; compiled callers call it per item).  It first
reads, over the input universe, each input's half-cell (a part of a key; the first input's also
holds the item's parameter group) and level, then the three Psi of that key at the levels.
Input positions are whole numbers in [2^52, 2^53), where float64 steps by exactly 1, and level
positions lie in [2^22, 2^23), where it steps by 2^-30: adding a table's start both rounds
(inputs to 2^-34 of the universe or finer, levels to 2^-30) and shifts exactly, so interpolation
sees the same differences wherever a table sits.  Everything that does not depend on the inputs
is made when the system is built: the input tables, and the Psi tables too unless there are
many parameter groups (then a group's are made the first time one of its items needs one).

Batch invariance: an item's result depends only on its own inputs and parameters (elementwise
arithmetic, exact min, additions in a fixed order), never on what else is in the batch.  A NaN
input gives NaN.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections import Counter
from collections.abc import Sequence

import numpy as np

from ..jit import kernel
from .defuzz import EMPTY
from .fast import UNITS, level_tables
from .rules import RuleBase
from .variables import Variable

Array = np.ndarray
Packed = tuple[Array, Array, Array, Array, Array]
MISSING = -math.inf  # partition_value while the item's level tables are not built yet
MAX_LABELS = 62  # output label sets are bit masks in int64
ORIGIN = 2.0**52  # float64 steps by exactly 1 from here to 2^53
INPUT_SPAN = 2.0**36  # positions per input table; a universe takes 2^34 to 2^35 of them
LEVEL_ORIGIN = 2.0**22  # float64 steps by 2^-30 (1 / UNITS) from here to 2^23
EAGER_TABLES = 256  # up to this many Psi tables are all built with the system, else lazily
MIN_WIDTH = 4  # positions of the narrowest hand-over (its four table points must differ)
HALF = UNITS / 2


def handovers(var: Variable) -> Array | None:
    """Where each label hands over to the next, (P, L - 1, 2): the falling edge [c, d] of the
    label, the rising edge of the next; None unless the labels partition the universe."""
    mfs = list(var.terms.values())
    if len(mfs) < 2 or any(mf.shape not in ("tri", "trap") for mf in mfs):
        return None
    rows = [mf.params[:, [0, 1, 1, 2]] if mf.shape == "tri" else mf.params for mf in mfs]
    a, b, c, d = np.moveaxis(np.stack(np.broadcast_arrays(*rows), axis=1), -1, 0)  # (P, L)
    chained = (c[:, :-1] == a[:, 1:]) & (d[:, :-1] == b[:, 1:]) & (c[:, :-1] < d[:, :-1])
    ends = (b[:, 0] <= var.lo) & (c[:, 0] >= var.lo) & (d[:, -2] <= var.hi) & (c[:, -1] >= var.hi)
    if not (np.all(chained) and np.all(ends) and np.all(b <= c)):
        return None
    return np.stack((c[:, :-1], d[:, :-1]), axis=-1)


def half_cells(n_labels: int) -> tuple[Array, Array]:
    """Dominant and other label (-1: none) of each half-cell: first the core of each label,
    then the two halves of each hand-over (the lower label dominates the left one)."""
    low = np.arange(n_labels - 1)
    dominant = np.concatenate((np.arange(n_labels), np.stack((low, low + 1), axis=1).ravel()))
    other = np.concatenate((np.full(n_labels, -1), np.stack((low + 1, low), axis=1).ravel()))
    return dominant, other


def _input_points(edges: Array, width: float, stride: int) -> tuple[Array, ...]:
    """Tables of code = half-cell * stride and of level over positions [0, width], for
    hand-overs `edges` (G, L - 1, 2) in positions: points, codes, levels, which to keep, each
    (G, 6 L).

    Per label its core (two points, fewer when it is empty), then its hand-over to the next:
    the left half, the level rising from 0 to about 1/2, then the right half falling back to 0.
    Where the half-cell changes the code jumps between neighbouring whole positions."""
    g, n = edges.shape[0], edges.shape[1] + 1
    a, b = edges[..., 0], edges[..., 1]
    first, last = np.zeros((g, 1)), np.full((g, 1), width)
    core = np.stack((np.hstack((first, b + 1)), np.hstack((a, last))), axis=-1)  # (G, L, 2)
    core_code = np.broadcast_to((np.arange(n) * stride)[:, None], core.shape)
    core_keep = np.stack((core[..., 0] <= core[..., 1], core[..., 0] < core[..., 1]), axis=-1)
    mid = a + (b - a) // 2
    cross = np.stack((a + 1, mid, mid + 1, b), axis=-1)  # (G, L - 1, 4)
    left = (n + 2 * np.arange(n - 1)) * stride
    cross_code = np.broadcast_to(
        np.stack((left, left, left + stride, left + stride), axis=-1), cross.shape
    )
    cross_level = np.stack((cross[..., 0] - a, mid - a, b - cross[..., 2], b - b), axis=-1)
    cross_level /= (b - a)[..., None]
    none = np.zeros((g, 1, 4))
    pos = np.concatenate((core, np.hstack((cross, none))), axis=-1)
    code = np.concatenate((core_code, np.hstack((cross_code, none))), axis=-1)
    level = np.concatenate((0 * core, np.hstack((cross_level, none))), axis=-1)
    keep = np.concatenate(
        (core_keep, np.hstack((np.ones((g, n - 1, 4), bool), none.astype(bool)))), axis=-1
    )
    return tuple(part.reshape(g, -1) for part in (pos, code, level, keep))


def _label_mask(table: Array, cells: list[tuple[Array, Array]], key: tuple, full: tuple) -> int:
    """Output labels (bit mask) of the rules on the dominant label of each input, and on either
    label of the inputs in `full`."""
    choices = []
    for j, (dominant, other) in enumerate(cells):
        labels = [dominant[key[j]]]
        if j in full and other[key[j]] >= 0:
            labels.append(other[key[j]])
        choices.append(labels)
    mask = 0
    for combo in itertools.product(*choices):
        if table[combo] >= 0:
            mask |= 1 << int(table[combo])
    return mask


def _subsets(items: Sequence[int], smallest: int = 0) -> list[tuple[int, ...]]:
    return [t for r in range(smallest, len(items) + 1) for t in itertools.combinations(items, r)]


@functools.lru_cache(maxsize=16)
def _terms(sizes: tuple[int, ...], consequents: bytes) -> tuple[Array, ...]:
    """Which Psi each input subset ({1}, {2}, {1, 2}: rows) reads for each local key (columns),
    and each Psi's components: mask number, read at 1 - l or not, coefficient; and the masks.
    Depends only on the rule table, so it is shared by every system built on it."""
    table = np.frombuffer(consequents, dtype=np.int64).reshape(sizes)
    cells = [half_cells(n) for n in sizes]
    subsets = _subsets(range(len(sizes)), 1)
    found: dict[tuple, int] = {}
    which = np.zeros((len(subsets), int(np.prod([len(d) for d, _ in cells]))), dtype=np.intp)
    for local, key in enumerate(itertools.product(*(range(len(d)) for d, _ in cells))):
        masks = {u: _label_mask(table, cells, key, u) for u in _subsets(range(len(sizes)))}
        for i, t in enumerate(subsets):
            terms: Counter[tuple[int, bool]] = Counter()
            for u in _subsets(t):
                terms[masks[u], False] += (-1) ** (len(t) - len(u))
            terms[masks[()], True] += (-1) ** (len(t) + 1)
            psi = tuple(sorted((m, r, c) for (m, r), c in terms.items() if c and m))
            which[i, local] = found.setdefault(psi, len(found))
    width = 2 ** len(sizes) + 1  # the most components a Psi can have
    rows = [list(psi) + [(0, False, 0)] * (width - len(psi)) for psi in found]
    values, mask_of = np.unique([[m for m, _, _ in row] for row in rows], return_inverse=True)
    reversed_ = np.array([[r for _, r, _ in row] for row in rows], dtype=bool)
    coef = np.array([[c for _, _, c in row] for row in rows], dtype=float)
    return which, mask_of.reshape(len(rows), width), reversed_, coef, values.astype(np.int64)


class LevelTables:
    """The Psi tables of each (parameter group, Psi) and the G_S tables they are made of,
    built when first needed and packed side by side; `first` (subsets, keys) gives where
    the table each key reads for each input subset begins in xp, -1 while unbuilt."""

    def __init__(self, out_mf: Array, w_a: Array, w_m: Array, terms: tuple[Array, ...]) -> None:
        self.mfs, self.w_a, self.w_m = out_mf, w_a, w_m
        self.which, self.mask_of, self.reversed, self.coef, self.masks = terms
        groups, n_psi, n_masks = len(out_mf), len(self.coef), len(self.masks)
        self.n_local = self.which.shape[1]
        self.first = np.full((len(self.which), groups * self.n_local), -1)
        self.table = np.full((groups, n_psi), -1)
        self.component = np.full((groups, n_masks), -1)
        self.comp_xp = np.zeros((0, out_mf.shape[2] + 2))
        self.comp_fp = np.zeros((0, out_mf.shape[2] + 2), dtype=complex)
        self.xp, self.fp = np.zeros(0), np.zeros(0, dtype=complex)
        self.table_first = np.zeros(0, dtype=np.int64)  # per table: its first point in xp
        self.longest = 0  # points of the longest table
        self.count = 0

    def build(self, keys: Array) -> None:
        """Make the tables of new keys (group * n_local + local key) readable."""
        group, local = np.divmod(keys, self.n_local)
        psi = self.which[:, local]
        owner = np.broadcast_to(group, psi.shape)
        pairs = np.unique(owner * self.table.shape[1] + psi)
        group_of, psi_of = np.divmod(pairs, self.table.shape[1])
        new = self.table[group_of, psi_of] < 0
        if new.any():
            self._add(group_of[new], psi_of[new])
        self.first[:, keys] = self.table_first[self.table[owner, psi]]

    def _add(self, group: Array, psi: Array) -> None:
        """Psi tables for (group, psi) pairs: each component read at the union of their
        breakpoints in [0, 1/2].  Rows sit 2 UNITS apart while built (an exact shift), so a
        table never depends on which others were built with it."""
        number = self.count + np.arange(len(psi))
        if number[-1] >= LEVEL_ORIGIN:
            raise ValueError("partition centroid: too many level tables")
        comp = self._components(np.broadcast_to(group[:, None], self.mask_of[psi].shape), psi)
        flip, coef = self.reversed[psi], self.coef[psi]
        rows = 2 * UNITS * np.arange(len(psi))
        x = self.comp_xp[comp]  # (R, C, N + 2)
        x = np.where(flip[..., None], UNITS - x, x)
        ends = np.concatenate((rows, rows + HALF))
        points = np.unique(np.concatenate(((x + rows[:, None, None])[x <= HALF], ends)))
        row = (points // (2 * UNITS)).astype(np.intp)
        level = points - rows[row]
        value = np.zeros(len(points), dtype=complex)
        for s in range(comp.shape[1]):  # components in a fixed order
            at = np.where(flip[row, s], UNITS - level, level) + rows[row]
            xp = (self.comp_xp[comp[:, s]] + rows[:, None]).ravel()
            value += coef[row, s] * np.interp(at, xp, self.comp_fp[comp[:, s]].ravel())
        first = len(self.xp) + np.searchsorted(row, np.arange(len(psi)))
        self.table_first = np.concatenate((self.table_first, first))
        self.longest = max(self.longest, int(np.bincount(row).max()))
        self.xp = np.concatenate((self.xp, LEVEL_ORIGIN + number[row] + level / UNITS))
        self.fp = np.concatenate((self.fp, value))
        self.table[group, psi] = number
        self.count += len(psi)

    def _components(self, group: Array, psi: Array) -> Array:
        """Rows of the G_S tables (R, C) of each Psi's components, made when missing."""
        mask = self.mask_of[psi]
        n_masks = self.component.shape[1]
        owner, which = np.divmod(np.unique(group * n_masks + mask), n_masks)
        fresh = self.component[owner, which] < 0
        owner, which = owner[fresh], which[fresh]
        if len(owner):
            bits = self.masks[which]
            cover = np.zeros((len(owner), self.mfs.shape[2]))
            for k in range(self.mfs.shape[1]):
                on = (bits >> k & 1).astype(bool)
                cover[on] = np.maximum(cover[on], self.mfs[owner[on], k])
            xp, fp = level_tables(cover, self.w_a, self.w_m)
            self.component[owner, which] = len(self.comp_xp) + np.arange(len(owner))
            self.comp_xp = np.vstack((self.comp_xp, xp))
            self.comp_fp = np.vstack((self.comp_fp, fp))
        return self.component[group, mask]


def _groups(variables: Sequence[Variable]) -> tuple[Array, Array]:
    """Each distinct set of MF parameters (all variables together): first items (G,), group of
    each item (P,)."""
    params = [np.concatenate([mf.params for mf in v.terms.values()], axis=1) for v in variables]
    p = max(len(x) for x in params)
    joint = np.hstack([np.broadcast_to(x, (p, x.shape[1])) for x in params])
    _, first, group = np.unique(joint, axis=0, return_index=True, return_inverse=True)
    return first, group.reshape(-1)


def _input_tables(
    edges: Sequence[Array], width: float, n_local: int
) -> tuple[Array, Array, Array, int]:
    """The first stage, packed: per group the code tables of both inputs (the first one's codes
    plus the group's first key), then their level tables; where each table begins in xp (G, 4)
    and the points of the longest."""
    groups, cells = edges[0].shape[0], 3 * (edges[1].shape[1] + 1) - 2
    (pos0, code0, level0, keep0), (pos1, code1, level1, keep1) = (
        _input_points(e, width, stride) for e, stride in zip(edges, (cells, 1), strict=True)
    )
    starts = ORIGIN + INPUT_SPAN * np.arange(groups * 4.0).reshape(groups, 4)
    pos = [pos0 + starts[:, :1], pos1 + starts[:, 1:2], pos0 + starts[:, 2:3], pos1 + starts[:, 3:]]
    code0 = code0 + n_local * np.arange(groups)[:, None]
    keep = np.hstack((keep0, keep1, keep0, keep1))
    xp, fp = np.hstack(pos)[keep], np.hstack((code0, code1, level0, level1))[keep]
    points = keep.reshape(groups * 4, -1).sum(axis=1)
    first = np.concatenate(([0], np.cumsum(points)[:-1])).reshape(groups, 4)
    return xp, fp, first, int(points.max())


class PartitionCentroid:
    """Crisp outputs (B,) of a two-input Mamdani system (centroid, min AND) whose inputs
    partition one universe; `partition_centroid` builds one where it applies.

    `packed` is what an evaluation reads, for `partition_value` in compiled callers:

    - consts (8,): the universe lo, hi; its span in positions and their slope (positions per
      unit); the empty-set threshold on the area (-inf where some rule always fires) and the
      default output below it; the points of the longest input table, of the longest Psi table;
    - first (P, 4) int: per item (P = 1: one row for every item) where its four input tables
      begin in cells: half-cell code of x0 (plus the group's first key), of x1, level of x0, of x1;
    - cells (2, n): the input tables side by side: positions, values (codes or levels);
    - level_first (3, K) int: per key (group * local keys + local key) where the Psi tables
      read at l_0, l_1 and min(l_0, l_1) begin in levels; -1 while not built;
    - levels (3, m): the Psi tables side by side: positions, area, first moment.

    With many parameter groups the Psi tables are made when first needed: `partition_value`
    then answers MISSING, the caller calls `build` with the items that got it and evaluates
    again with the new `packed` (a build replaces its arrays).
    """

    def __init__(
        self,
        universe: tuple[float, float],
        edges: Sequence[Array],
        group: Array,
        levels: LevelTables,
        empty: tuple[float, float] | None,
    ) -> None:
        lo, hi = universe
        scale = _scale(lo, hi)
        if len(levels.mfs) * 4 >= 2**52 / INPUT_SPAN:
            raise ValueError("partition centroid: too many parameter sets")
        width = float(np.rint((hi - lo) * scale))
        at = [np.rint((e - lo) * scale) for e in edges]
        cell_xp, cell_fp, first, longest = _input_tables(at, width, levels.n_local)
        # where some rule always fires there is no empty set: no threshold, no default
        threshold, default = (
            (-math.inf, math.nan) if empty is None else (EMPTY * empty[0], empty[1])
        )
        span = (hi - lo) * scale  # the universe's positions run from 0 to span
        slope = (span - 0.0) / (hi - lo)  # as np.interp computes it
        self._consts = np.array([lo, hi, span, slope, threshold, default, longest, 0])
        self._first = first[group]  # (P, 4)
        self._cells = np.stack((cell_xp, cell_fp))
        self._group, self._levels = group, levels
        lazy = len(levels.mfs) * len(levels.coef) > EAGER_TABLES
        # few tables: all of them now, so that an evaluation never misses one
        self._build(np.arange(0 if lazy else len(levels.mfs)))

    def __call__(self, x: Sequence[Array]) -> Array:
        """Crisp output (B,) for inputs x, two of (B,)."""
        x0, x1 = (np.asarray(v, dtype=float) for v in x)
        if len(x1) != len(x0) or len(self._first) not in (1, len(x0)):
            raise ValueError(
                f"partition centroid: inputs of {len(x0)} and {len(x1)} items for "
                f"{len(self._first)} parameter sets (expected equal lengths, one item per set)"
            )
        out = np.empty(len(x0))
        if _evaluate(self.packed, x0, x1, out):
            self.build(np.flatnonzero(out == MISSING))
            _evaluate(self.packed, x0, x1, out)
        return out

    def build(self, items: Array) -> None:
        """Make the Psi tables of the parameter groups of `items` (batch item numbers), all of
        a group's keys at once: an episode soon visits most of them, and one build of many
        tables costs far less than many of few."""
        self._build(np.unique(self._group[items if len(self._group) > 1 else 0]))

    def _build(self, groups: Array) -> None:
        levels = self._levels
        if len(groups):
            levels.build((groups[:, None] * levels.n_local + np.arange(levels.n_local)).ravel())
        self._consts[7] = levels.longest
        tables = np.vstack((levels.xp, levels.fp.real, levels.fp.imag))
        self.packed: Packed = (self._consts, self._first, self._cells, levels.first, tables)


@kernel
def _search(x: float, xp: Array, lo: int, hi: int) -> int:
    """The last j in [lo, hi) with xp[j] <= x, for xp[lo] <= x and x < xp[hi] (or hi = len(xp)):
    where np.interp interpolates from (numpy's search finds that same j in a sorted xp)."""
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if x >= xp[mid]:
            lo = mid
        else:
            hi = mid
    return lo


@kernel
def _line(x: float, xp: Array, fp: Array, j: int) -> float:
    """np.interp's value at x from the point j it found, bit for bit where xp and fp are finite
    (as here: numpy's retry where the slope gives NaN then never applies)."""
    if j == len(xp) - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    return slope * (x - xp[j]) + fp[j]


@kernel
def _position(x: float, consts: Array) -> float:
    """np.interp(x, [lo, hi], [0, span]) for x not NaN."""
    if x <= consts[0]:
        return 0.0
    if x >= consts[1]:
        return consts[2]
    return consts[3] * (x - consts[0])


@kernel
def _input(
    cells: Array, code: int, level: int, position: float, longest: int
) -> tuple[float, float]:
    """Half-cell code and level of an input at `position` in the universe, read in the tables
    that begin at cells[:, code] and cells[:, level].  Both have the same points, so one search
    serves both; adding a table's start rounds the position, alike for both (their starts are
    even whole numbers)."""
    xp, fp = cells[0], cells[1]
    x = xp[code] + position
    j = _search(x, xp, code, min(code + longest, len(xp)))
    return _line(x, xp, fp, j), _line(xp[level] + position, xp, fp, j + level - code)


@kernel
def _psi(levels: Array, lo: int, level: float, longest: int) -> tuple[float, float]:
    """Area and moment of the Psi table that begins at levels[:, lo], at `level` (rounded to
    whole levels): np.interp of complex values (numpy's interp_complex, whose slope is each
    part's step times the inverse width)."""
    xp, area, moment = levels[0], levels[1], levels[2]
    x = xp[lo] + level
    j = _search(x, xp, lo, min(lo + longest, len(xp)))
    if j == len(xp) - 1 or xp[j] == x:
        return area[j], moment[j]
    inv, dx = 1.0 / (xp[j + 1] - xp[j]), x - xp[j]
    return (
        (area[j + 1] - area[j]) * inv * dx + area[j],
        (moment[j + 1] - moment[j]) * inv * dx + moment[j],
    )


@kernel
def partition_value(packed: Packed, x0: float, x1: float, item: int) -> float:
    """Crisp output of batch item `item` of a PartitionCentroid for inputs (x0, x1), as its
    __call__ gives it: NaN for a NaN input, MISSING while the item's Psi tables are not built.

    Each input's position in its universe reads its half-cell code and level in the item's
    tables; their key reads the three Psi at l_0, l_1, min(l_0, l_1), summed in that order.
    """
    consts, first, cells, level_first, levels = packed
    if math.isnan(x0) or math.isnan(x1):
        return math.nan
    at, longest = first[item if len(first) > 1 else 0], int(consts[6])
    code0, l0 = _input(cells, at[0], at[2], _position(x0, consts), longest)
    code1, l1 = _input(cells, at[1], at[3], _position(x1, consts), longest)
    key = int(code0 + code1)
    if level_first[0, key] < 0:
        return MISSING
    a0, m0 = _psi(levels, level_first[0, key], l0, int(consts[7]))
    a1, m1 = _psi(levels, level_first[1, key], l1, int(consts[7]))
    a2, m2 = _psi(levels, level_first[2, key], min(l0, l1), int(consts[7]))
    area, moment = a0 + a1 + a2, m0 + m1 + m2
    return moment / area if area > consts[4] else consts[5]


@kernel
def _evaluate(packed: Packed, x0: Array, x1: Array, out: Array) -> int:
    """partition_value of every item into out (B,); how many are MISSING."""
    missing = 0
    for b in range(len(out)):
        out[b] = partition_value(packed, x0[b], x1[b], b)
        missing += out[b] == MISSING
    return missing


def _scale(lo: float, hi: float) -> float:
    """Positions per unit of the input universe: a power of 2, 2^34 to 2^35 over [lo, hi]."""
    return float(2.0 ** (34 - np.floor(np.log2(hi - lo))))


def partition_centroid(
    inputs: Sequence[Variable],
    output: Variable,
    rules: RuleBase,
    grid: Array,
    weights: tuple[Array, Array],
    empty: tuple[float, float],
) -> PartitionCentroid | None:
    """The partition path for a centroid system with the min AND, or None where it does not
    apply: not two inputs, more than MAX_LABELS output labels, input universes that differ,
    or labels that do not partition them.

    `grid` is the output grid and `weights` its trapezoid weights (area, moment); `empty`
    (width, default) is the empty-set rule of defuzz.from_moments, applied unless every
    input combination has a rule (the strongest then fires at 1/2 or more).
    """
    if len(inputs) != 2 or len(output.labels) > MAX_LABELS:
        return None
    universe = (inputs[0].lo, inputs[0].hi)
    edges = [e for e in (handovers(v) for v in inputs) if e is not None]
    if (inputs[1].lo, inputs[1].hi) != universe or len(edges) != 2:
        return None
    first, group = _groups((*inputs, output))
    per_group = [np.broadcast_to(e, (len(group), *e.shape[1:]))[first] for e in edges]
    lo, scale = universe[0], _scale(*universe)
    if any(np.any(np.diff(np.rint((e - lo) * scale)) < MIN_WIDTH) for e in per_group):
        return None
    sizes = (len(inputs[0].labels), len(inputs[1].labels))
    table = np.full(sizes, -1, dtype=np.int64)
    table[tuple(rules.antecedents.T)] = rules.consequents
    out_mf = output.select(first).on_grid(grid)
    mfs = np.broadcast_to(out_mf, (len(first), *out_mf.shape[1:]))
    levels = LevelTables(mfs, *weights, _terms(sizes, table.tobytes()))
    fires = (
        bool(np.all(table >= 0)) and (np.minimum(mfs, 0.5) @ weights[0]).min() > EMPTY * empty[0]
    )
    return PartitionCentroid(universe, per_group, group, levels, None if fires else empty)
