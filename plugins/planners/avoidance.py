"""The FAPF's fuzzy obstacle-avoidance layer (the rule bases are OUR design, [RECON]).

Inputs, each normalised by the avoidance range: the front distance F = S1, the nearer side
N = min(left, right) and, while following an obstacle, the distance S on the followed side.
Mamdani systems give the collision risk (F, N), and while following: the turn away from the
followed obstacle (F, S; negative = back towards it, to keep contact round corners) and the
speed factor.  The paper states only the behaviour (turn away while the risk is high, then an
axis correction back to the APF); these tables are a reconstruction that shows it.

The systems are evaluated on the toolkit's partition path, by its kernel: compiled callers (the
FAPF's period) take the tables of all three packed in one array (`tables`) and call `risk` and
`follow` per episode.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from fapf_core.fuzzy.inference import Mamdani
from fapf_core.fuzzy.membership import MF
from fapf_core.fuzzy.partition import Packed, partition_value
from fapf_core.fuzzy.rules import RuleBase
from fapf_core.fuzzy.variables import Variable
from fapf_core.jit import inline, kernel
from fapf_core.mathutil import clip

Array = np.ndarray
RISK, TURN, SPEED = range(3)  # the systems, in the order of their tables
TABLES = 5  # arrays of a PartitionCentroid's packed tables
Systems = tuple[Packed, Packed, Packed]  # the risk, turn and speed systems' tables
Tables = tuple[Array, Array]  # their pack: floats, integers (`pack`)

DISTANCE = ("Near", "Medium", "Far")

RISK_TABLE = """
            Near    Medium  Far
    Near    High    High    High
    Medium  High    Medium  Medium
    Far     Medium  Low     Low
"""
"""Rows: front distance F; columns: nearer-side distance N; cell: collision risk."""

TURN_TABLE = """
            Near    Medium  Far
    Near    Big     Big     Big
    Medium  Medium  Medium  Small
    Far     Small   Zero    Toward
"""
"""Rows: F; columns: followed-side distance S; cell: turn away from the followed obstacle."""

SPEED_TABLE = """
            Near    Medium  Far
    Near    Slow    Slow    Slow
    Medium  Slow    Medium  Medium
    Far     Medium  Fast    Medium
"""
"""Rows: F; columns: S; cell: speed factor while following."""


def _labels(name: str, centres: dict[str, float]) -> Variable:
    """Symmetric triangles peaking at the centres; the universe extends one gap past each end
    so that the outer labels are whole triangles and defuzzify to exactly their centre."""
    peaks = list(centres.values())
    edges = [2 * peaks[0] - peaks[1], *peaks, 2 * peaks[-1] - peaks[-2]]
    terms = {
        label: MF.make("tri", edges[i], edges[i + 1], edges[i + 2])
        for i, label in enumerate(centres)
    }
    return Variable(name, edges[0], edges[-1], terms)


def distance_variable(name: str) -> Variable:
    """Near / Medium / Far over the normalised distance [0, 1] (1 = the avoidance range)."""
    terms = {
        "Near": MF.make("trap", -1.0, -1.0, 0.2, 0.5),
        "Medium": MF.make("tri", 0.2, 0.5, 0.8),
        "Far": MF.make("trap", 0.5, 0.8, 2.0, 2.0),
    }
    return Variable(name, 0.0, 1.0, terms)


def _system(table: str, output: Variable) -> Mamdani:
    """A two-input system; tables are checked complete and consistent (not continuous: a wall
    dead ahead always means a big turn, whatever the side distance)."""
    rules = RuleBase.from_grid(
        table, rows=DISTANCE, cols=DISTANCE, output=output.labels, continuous=False
    )
    inputs = [distance_variable("front"), distance_variable("side")]
    return Mamdani(inputs, output, rules, default=0.0)


class Avoidance:
    """The risk, turn and speed systems, evaluated on normalised distances (B,).

    Evaluated on the toolkit's partition path (exact to about 1e-9, batch-invariant): the
    closed loop is chaotic, so a change of that size can move a single run's outcome; compare
    rates over seeds (the shipped parameters were re-checked on it: tests/test_tune.py)."""

    def __init__(self) -> None:
        turn = _labels(
            "turn",
            {
                "Toward": -np.pi / 8,
                "Zero": 0.0,
                "Small": np.pi / 8,
                "Medium": np.pi / 4,
                "Big": np.pi / 2,
            },
        )
        speed = _labels("speed", {"Slow": 0.1, "Medium": 0.5, "Fast": 1.0})
        risk = _labels("risk", {"Low": 0.0, "Medium": 0.5, "High": 1.0})
        self.risk_system = _system(RISK_TABLE, risk)
        self.turn_system = _system(TURN_TABLE, turn)
        self.speed_system = _system(SPEED_TABLE, speed)
        systems = (self.risk_system, self.turn_system, self.speed_system)
        self.tables = pack([_partition_tables(s) for s in systems])

    def risk(self, front: Array, nearer: Array) -> Array:
        """Collision risk in [0, 1]."""
        return self._outputs(front, nearer)[RISK]

    def follow(self, front: Array, followed: Array) -> tuple[Array, Array]:
        """Turn away from the followed obstacle (rad, -pi/8 .. pi/2) and speed factor (0 .. 1)."""
        out = self._outputs(front, followed)
        return out[TURN], out[SPEED]

    def _outputs(self, front: Array, side: Array) -> Array:
        x0, x1 = np.broadcast_arrays(np.asarray(front, float), np.asarray(side, float))
        out = np.empty((3, x0.size))
        _evaluate(*self.tables, x0.ravel(), x1.ravel(), out)
        return out.reshape(3, *x0.shape)


@functools.cache
def avoidance_tables() -> Tables:
    """The packed tables of the avoidance systems, built once per process (they are fixed)."""
    return Avoidance().tables


def _partition_tables(system: Mamdani) -> Packed:
    """A system's partition tables, all built (one parameter group: made with the system)."""
    partition = system.partition
    if partition is None or np.any(partition.packed[3] < 0):
        raise ValueError("avoidance: each system must take the partition path, tables built")
    return partition.packed


def pack(systems: list[Packed]) -> Tables:
    """The tables of several partition systems in two flat arrays (floats and integers), two
    kernel arguments instead of five per system: the integers begin with a header of (start,
    rows, columns) per table, each table in the array of its kind; `systems` reads them back."""
    arrays = [np.atleast_2d(a) for packed in systems for a in packed]
    floats: list[Array] = []
    ints: list[Array] = [np.zeros(3 * len(arrays), dtype=np.int64)]
    for i, a in enumerate(arrays):
        parts = ints if a.dtype.kind == "i" else floats
        ints[0][3 * i : 3 * i + 3] = (sum(x.size for x in parts), *a.shape)
        parts.append(a.ravel())
    return np.concatenate(floats).astype(float), np.concatenate(ints).astype(np.int64)


@inline
def _view(flat: Array, header: Array, i: int) -> Array:
    """Table i of a pack, in its flat array, as the 2-D array it was."""
    start, rows, cols = header[3 * i], header[3 * i + 1], header[3 * i + 2]
    return flat[start : start + rows * cols].reshape(rows, cols)


@inline
def systems(tables: Tables) -> Systems:
    """The systems' partition tables (each a PartitionCentroid.packed) from their pack:
    read once per kernel call, not per item."""
    return _packed(tables, RISK), _packed(tables, TURN), _packed(tables, SPEED)


@inline
def _packed(tables: Tables, s: int) -> Packed:
    """System s's tables, of the kinds of PartitionCentroid.packed: consts (a row), first,
    cells, level_first, levels."""
    floats, ints = tables
    i = TABLES * s
    consts = _view(floats, ints, i)[0]
    first, cells = _view(ints, ints, i + 1), _view(floats, ints, i + 2)
    return consts, first, cells, _view(ints, ints, i + 3), _view(floats, ints, i + 4)


@inline
def risk(systems: Systems, front: float, nearer: float) -> float:
    """Collision risk in [0, 1] from the normalised front and nearer-side distances."""
    return clip(partition_value(systems[RISK], front, nearer, 0), 0.0, 1.0)


@inline
def follow(systems: Systems, front: float, followed: float) -> tuple[float, float]:
    """Turn away from the followed obstacle (rad, -pi/8 .. pi/2) and speed factor (0 .. 1)."""
    turn = partition_value(systems[TURN], front, followed, 0)
    speed = partition_value(systems[SPEED], front, followed, 0)
    return clip(turn, -math.pi / 8, math.pi / 2), clip(speed, 0.0, 1.0)


@kernel
def _evaluate(floats: Array, ints: Array, front: Array, side: Array, out: Array) -> None:
    """risk, turn and speed (3, B) of every item, each on (front, side)."""
    layer = systems((floats, ints))
    for b in range(len(front)):
        out[RISK, b] = risk(layer, front[b], side[b])
        out[TURN, b], out[SPEED, b] = follow(layer, front[b], side[b])
