"""The paper's fuzzy PD controller (one FLC): e, de -> u on normalised universes [-1, 1].

Our interpretation (reference/paper-notes.md §6.2-6.3, [RECON]):

- 7 labels NB NM NS Z PS PM PB with centres {-c3, -c2, -c1, 0, c1, c2, c3}, 0 < c1 < c2 < c3 <= 1;
- inputs: triangles between neighbouring centres, NB and PB shoulders reaching the edges +-1;
- output: sigmoids for NB and PB, differences of sigmoids (dsigmf) inside, each label crossing 0.5
  midway between its centre and its neighbours', with slope `steepness / half-gap`;
- the Mac Vicar-Whelan rule table, min AND, max aggregation, centroid.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from .inference import Mamdani
from .membership import MF
from .rules import RuleBase
from .variables import Variable

Array = np.ndarray
LABELS = ("NB", "NM", "NS", "Z", "PS", "PM", "PB")

MAC_VICAR_WHELAN = """
        NB  NM  NS  Z   PS  PM  PB
    NB  NB  NB  NB  NB  NM  NS  Z
    NM  NB  NB  NB  NM  NS  Z   PS
    NS  NB  NB  NM  NS  Z   PS  PM
    Z   NB  NM  NS  Z   PS  PM  PB
    PS  NM  NS  Z   PS  PM  PB  PB
    PM  NS  Z   PS  PM  PB  PB  PB
    PB  Z   PS  PM  PB  PB  PB  PB
"""
"""Rows: error e; columns: change of error; cell: output.  Output index = clip(i_e + i_de)."""


def mac_vicar_whelan() -> RuleBase:
    """The 49-rule table, checked complete, consistent and continuous."""
    return RuleBase.from_grid(MAC_VICAR_WHELAN, rows=LABELS, cols=LABELS, output=LABELS)


def centres_from_ratios(c3: Any, r2: Any, r1: Any) -> Array:
    """(B, 3) centres c1 < c2 < c3 from the outer centre and two ratios in (0, 1).

    c2 = r2 c3 and c1 = r1 c2: every point of the box c3 in (0, 1], r1, r2 in (0, 1) is a valid
    ordered set, so an optimiser may sample the three independently.
    """
    c3 = np.atleast_1d(np.asarray(c3, dtype=float))
    c2 = np.asarray(r2, dtype=float) * c3
    c1 = np.asarray(r1, dtype=float) * c2
    return np.stack(np.broadcast_arrays(c1, c2, c3), axis=1)


def _full(centres: Array) -> list[Array]:
    c1, c2, c3 = (centres[:, i] for i in range(3))
    return [-c3, -c2, -c1, np.zeros_like(c1), c1, c2, c3]


def input_variable(name: str, centres: Array) -> Variable:
    """Seven triangular labels over [-1, 1] from centres (B, 3)."""
    c = _full(centres)
    one = np.ones_like(c[0])
    terms = {"NB": MF.make("trap", -one, -one, c[0], c[1])}
    for k in range(1, 6):
        terms[LABELS[k]] = MF.make("tri", c[k - 1], c[k], c[k + 1])
    terms["PB"] = MF.make("trap", c[5], c[6], one, one)
    return Variable(name, -1.0, 1.0, terms)


def output_variable(name: str, centres: Array, steepness: float = 4.0) -> Variable:
    """Seven sigmoid-type labels over [-1, 1] from centres (B, 3)."""
    c = _full(centres)
    mids = [(c[k] + c[k + 1]) / 2 for k in range(6)]
    slopes = [2 * steepness / (c[k + 1] - c[k]) for k in range(6)]
    terms = {"NB": MF.make("sigmoid", mids[0], -slopes[0])}
    for k in range(1, 6):
        terms[LABELS[k]] = MF.make("dsigmoid", mids[k - 1], slopes[k - 1], mids[k], slopes[k])
    terms["PB"] = MF.make("sigmoid", mids[5], slopes[5])
    return Variable(name, -1.0, 1.0, terms)


def pd_flc(
    e_centres: Array,
    de_centres: Array,
    u_centres: Array,
    *,
    steepness: float = 4.0,
    resolution: int = 201,
    and_op: Literal["min", "prod"] = "min",
) -> Mamdani:
    """One FLC; centres are (P, 3) with P = 1 (shared) or one row per batch item."""
    return Mamdani(
        [input_variable("e", e_centres), input_variable("de", de_centres)],
        output_variable("u", u_centres, steepness),
        mac_vicar_whelan(),
        and_op=and_op,
        resolution=resolution,
        default=0.0,
    )
