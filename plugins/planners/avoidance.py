"""The FAPF's fuzzy obstacle-avoidance layer (the rule bases are OUR design, [RECON]).

Inputs, each normalised by the avoidance range: the front distance F = S1, the nearer side
N = min(left, right) and, while following an obstacle, the distance S on the followed side.
Mamdani systems give the collision risk (F, N), and while following: the turn away from the
followed obstacle (F, S; negative = back towards it, to keep contact round corners) and the
speed factor.  The paper states only the behaviour (turn away while the risk is high, then an
axis correction back to the APF); these tables are a reconstruction that shows it.
"""

from __future__ import annotations

import numpy as np

from fapf_core.fuzzy.inference import Mamdani
from fapf_core.fuzzy.membership import MF
from fapf_core.fuzzy.rules import RuleBase
from fapf_core.fuzzy.variables import Variable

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

    def risk(self, front: np.ndarray, nearer: np.ndarray) -> np.ndarray:
        """Collision risk in [0, 1]."""
        return np.clip(self.risk_system(front, nearer, path="fast"), 0.0, 1.0)

    def follow(self, front: np.ndarray, followed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Turn away from the followed obstacle (rad, -pi/8 .. pi/2) and speed factor (0 .. 1)."""
        turn = np.clip(self.turn_system(front, followed, path="fast"), -np.pi / 8, np.pi / 2)
        speed = np.clip(self.speed_system(front, followed, path="fast"), 0.0, 1.0)
        return turn, speed
