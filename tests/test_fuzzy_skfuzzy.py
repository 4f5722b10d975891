"""Equivalence with scikit-fuzzy: the same FLC (MFs, 49 rules, min/max, centroid) in skfuzzy.

Both use skfuzzy's universes: inputs on a fine grid (skfuzzy interpolates input MFs on it), the
output on our defuzzification grid.  Tolerance: 1e-3 of the output range.  skfuzzy's per-call
graph building costs ~0.1-0.2 s here, so the inputs go in as one array (~2 ms per input).
"""

from __future__ import annotations

import numpy as np
import pytest
import skfuzzy as fuzz
from skfuzzy import control as ctrl

from fapf_core.fuzzy.pd import LABELS, centres_from_ratios, mac_vicar_whelan, pd_flc

# skfuzzy 0.5 calls np.maximum with three positional arguments (deprecated in numpy 2)
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning:skfuzzy")
RESOLUTION = 401
STEEPNESS = 4.0


def _inputs(name: str, c: np.ndarray) -> ctrl.Antecedent:
    var = ctrl.Antecedent(np.linspace(-1, 1, 4001), name)
    x, (c1, c2, c3) = var.universe, c
    full = [-c3, -c2, -c1, 0.0, c1, c2, c3]
    var["NB"] = fuzz.trapmf(x, [-1, -1, -c3, -c2])
    for k in range(1, 6):
        var[LABELS[k]] = fuzz.trimf(x, full[k - 1 : k + 2])
    var["PB"] = fuzz.trapmf(x, [c2, c3, 1, 1])
    return var


def _output(c: np.ndarray) -> ctrl.Consequent:
    var = ctrl.Consequent(np.linspace(-1, 1, RESOLUTION), "u", defuzzify_method="centroid")
    x, (c1, c2, c3) = var.universe, c
    full = [-c3, -c2, -c1, 0.0, c1, c2, c3]
    mid = [(full[k] + full[k + 1]) / 2 for k in range(6)]
    slope = [2 * STEEPNESS / (full[k + 1] - full[k]) for k in range(6)]
    var["NB"] = fuzz.sigmf(x, mid[0], -slope[0])
    for k in range(1, 6):
        var[LABELS[k]] = fuzz.dsigmf(x, mid[k - 1], slope[k - 1], mid[k], slope[k])
    var["PB"] = fuzz.sigmf(x, mid[5], slope[5])
    return var


def _skfuzzy_flc(ce, cde, cu) -> ctrl.ControlSystemSimulation:
    e, de, u = _inputs("e", ce), _inputs("de", cde), _output(cu)
    base = mac_vicar_whelan()
    rules = [
        ctrl.Rule(e[LABELS[i]] & de[LABELS[j]], u[LABELS[c]])
        for (i, j), c in zip(base.antecedents.tolist(), base.consequents.tolist(), strict=True)
    ]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)


def test_same_output_as_scikit_fuzzy_on_random_inputs():
    rng = np.random.default_rng(2024)
    ce, cde, cu = (
        centres_from_ratios(*p)[0] for p in [(0.9, 0.6, 0.4), (1.0, 0.7, 0.5), (0.95, 0.65, 0.45)]
    )
    sim = _skfuzzy_flc(ce, cde, cu)
    ours = pd_flc(ce[None], cde[None], cu[None], steepness=STEEPNESS, resolution=RESOLUTION)
    n = 3000
    e, de = rng.uniform(-1, 1, (2, n))
    e[:4], de[:4] = [-1, 1, 0, 1], [-1, 1, 0, -1]  # corners and centre
    sim.input["e"], sim.input["de"] = e, de  # skfuzzy's array input: one compute, n results
    sim.compute()
    theirs = np.asarray(sim.output["u"])
    assert theirs.shape == (n,)
    mine = ours(e, de)
    assert np.ptp(theirs) > 1.5  # the inputs cover the whole output range
    assert np.abs(mine - theirs).max() <= 1e-3 * 2.0
    assert np.abs(ours(e, de, path="general") - theirs).max() <= 1e-3 * 2.0
