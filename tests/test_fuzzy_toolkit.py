"""Fuzzy toolkit: membership shapes, defuzzifiers, rule-table checks, batching and the fast path."""

from __future__ import annotations

import numpy as np
import pytest
from test_fuzzy_partition import incomplete_avoidance_system

from fapf_core.errors import ConfigError
from fapf_core.fuzzy import defuzz
from fapf_core.fuzzy.inference import Mamdani
from fapf_core.fuzzy.membership import MF, dsigmf, gaussmf, sigmf, trapmf, trimf
from fapf_core.fuzzy.pd import (
    LABELS,
    MAC_VICAR_WHELAN,
    centres_from_ratios,
    mac_vicar_whelan,
    pd_flc,
)
from fapf_core.fuzzy.rules import RuleBase
from fapf_core.fuzzy.variables import Variable


def test_triangle_and_trapezoid_at_known_points():
    x = np.array([-1.0, 0.0, 0.5, 1.0, 1.5, 2.0, 3.0])
    assert np.allclose(trimf(x, 0.0, 1.0, 2.0), [0, 0, 0.5, 1, 0.5, 0, 0])
    assert np.allclose(trapmf(x, 0.0, 1.0, 1.5, 3.0), [0, 0, 0.5, 1, 1, 2 / 3, 0])
    # shoulders: a == b is 1 from a on, c == d is 1 up to d
    assert np.allclose(trapmf(x, -1.0, -1.0, 0.0, 1.0), [1, 1, 0.5, 0, 0, 0, 0])
    assert np.allclose(trimf(x, 1.0, 2.0, 2.0), [0, 0, 0, 0, 0.5, 1, 0])


def test_sigmoid_dsigmoid_gauss_at_known_points():
    assert np.allclose(sigmf([0.0, 1.0], 1.0, 2.0), [1 / (1 + np.e**2), 0.5])
    assert np.allclose(sigmf([0.0], 0.0, -5.0), [0.5])
    bump = dsigmf([-10.0, 0.0, 10.0], -1.0, 8.0, 1.0, 8.0)
    assert bump[0] < 1e-6 and bump[2] < 1e-6 and bump[1] == pytest.approx(1 - 2 / (1 + np.e**8))
    # different slopes would dip below zero far right: clipped to a valid membership
    assert dsigmf([5.0], 0.0, 1.0, 1.0, 10.0)[0] >= 0.0
    assert np.allclose(gaussmf([0.0, 1.0], 0.0, 1.0), [1.0, np.exp(-0.5)])


def test_mf_params_per_batch_item():
    mf = MF.make("tri", [0.0, -1.0], 1.0, 2.0)  # two parameter sets
    assert mf.batch == 2
    assert np.allclose(mf(np.array([0.5, 0.0])), [0.5, 0.5])
    assert mf(np.linspace(0, 2, 5)[None, :]).shape == (2, 5)
    with pytest.raises(ValueError, match="unknown membership shape 'bell'"):
        MF.make("bell", 1, 2, 3)


def test_ramps_equal_the_membership_functions():
    """The all-labels-at-once ramps give exactly trimf/trapmf, shoulders and clipping included."""
    rng = np.random.default_rng(4)
    var = pd_flc(*[_random_centres(rng, 5)] * 3).inputs[0]
    assert var.ramps is not None
    x = rng.uniform(-1.5, 1.5, 5)  # beyond the universe too: clipped to [-1, 1]
    direct = np.stack([mf(np.clip(x, -1, 1)) for mf in var.terms.values()], axis=1)
    assert np.array_equal(var.fuzzify(x), direct)
    step = Variable(
        "s", -1, 1, {"lo": MF.make("trap", -1, -1, 0, 0), "hi": MF.make("trap", 0, 0, 1, 1)}
    )
    assert step.ramps is None  # a step inside the universe: evaluated by the MFs themselves
    assert np.array_equal(step.fuzzify(np.array([-0.5, 0.0, 0.5])), [[1, 0], [1, 1], [0, 1]])


def test_defuzzifiers_on_hand_computable_sets():
    grid = np.linspace(0.0, 4.0, 401)
    box = ((grid >= 1.0) & (grid <= 3.0)).astype(float)[None, :]
    tri = trimf(grid, 0.0, 3.0, 4.0)[None, :]  # centroid (0 + 3 + 4) / 3
    assert defuzz.centroid(grid, box, -1)[0] == pytest.approx(2.0)
    assert defuzz.centroid(grid, tri, -1)[0] == pytest.approx(7 / 3)
    assert defuzz.bisector(grid, box, -1)[0] == pytest.approx(2.0)
    assert defuzz.bisector(grid, tri, -1)[0] == pytest.approx(np.sqrt(6), abs=1e-3)  # x^2/6 = 1
    assert defuzz.mean_of_maximum(grid, box, -1)[0] == pytest.approx(2.0)
    assert defuzz.mean_of_maximum(grid, tri, -1)[0] == pytest.approx(3.0)
    s, centres = np.array([[0.25, 0.75]]), np.array([[1.0, 3.0]])
    assert defuzz.weighted_average(s, centres, -1)[0] == pytest.approx(2.5)


def test_defuzzifiers_return_default_for_an_empty_set():
    grid = np.linspace(-1, 1, 11)
    empty = np.zeros((2, 11))
    for method in defuzz.GRID_METHODS.values():
        assert np.array_equal(method(grid, empty, 0.25), [0.25, 0.25])
    assert defuzz.weighted_average(np.zeros((1, 2)), np.ones((1, 2)), 0.25)[0] == 0.25


def test_mac_vicar_whelan_table_is_the_index_sum_rule():
    base = mac_vicar_whelan()
    assert len(base) == 49
    for (i, j), c in zip(base.antecedents.tolist(), base.consequents.tolist(), strict=True):
        assert c == min(max(i + j - 3, 0), 6)


def _replace_cell(row: str, col_index: int, label: str) -> str:
    lines = MAC_VICAR_WHELAN.strip().splitlines()
    for n, line in enumerate(lines):
        cells = line.split()
        if cells[0] == row and n > 0:
            cells[col_index + 1] = label
            lines[n] = " ".join(cells)
    return "\n".join(lines)


def test_rule_table_refuses_incomplete_discontinuous_and_unknown():
    kw = {"rows": LABELS, "cols": LABELS, "output": LABELS}
    with pytest.raises(ConfigError, match="row NS, column Z: incomplete"):
        RuleBase.from_grid(_replace_cell("NS", 3, "-"), **kw)
    with pytest.raises(ConfigError, match="neighbouring rules may differ by at most one label"):
        RuleBase.from_grid(_replace_cell("Z", 3, "PB"), **kw)
    with pytest.raises(ConfigError, match="unknown label 'PMM' \\(did you mean 'PM'\\?\\)"):
        RuleBase.from_grid(_replace_cell("Z", 3, "PMM"), **kw)
    with pytest.raises(ConfigError, match="expected rows"):
        RuleBase.from_grid(MAC_VICAR_WHELAN.replace("\n    PM ", "\n    PX "), **kw)


def test_rule_list_refuses_inconsistent_and_missing_rules():
    labels = (("N", "P"), ("N", "P"))
    rules = [(("N", "N"), "N"), (("N", "P"), "Z"), (("P", "N"), "Z"), (("P", "P"), "P")]
    base = RuleBase.from_rules(rules, labels, ("N", "Z", "P"))
    assert base.grid() == [["N", "Z"], ["Z", "P"]]
    with pytest.raises(ConfigError, match="inconsistent: IF N AND P THEN P"):
        RuleBase.from_rules([*rules, (("N", "P"), "P")], labels, ("N", "Z", "P"))
    with pytest.raises(ConfigError, match="no rule for P AND P"):
        RuleBase.from_rules(rules[:3], labels, ("N", "Z", "P"))
    partial = RuleBase.from_rules(rules[:3], labels, ("N", "Z", "P"), complete=False)
    assert len(partial) == 3


def _two_rule_system(default: float | None = None) -> Mamdani:
    x = Variable(
        "x", 0.0, 1.0, {"low": MF.make("tri", 0.0, 0.0, 0.3), "high": MF.make("tri", 0.7, 1.0, 1.0)}
    )
    y = Variable(
        "y",
        -1.0,
        1.0,
        {"neg": MF.make("trap", -1, -1, -0.5, 0), "pos": MF.make("trap", 0, 0.5, 1, 1)},
    )
    rules = RuleBase.from_rules([(("low",), "neg"), (("high",), "pos")], [x.labels], y.labels)
    return Mamdani([x], y, rules, default=default)


def test_no_rule_fires_gives_the_default_not_nan():
    system = _two_rule_system()
    out = system(np.array([0.5, 0.0, 1.0]))
    assert out[0] == 0.0  # universe midpoint
    assert out[1] < -0.5 and out[2] > 0.5
    assert system(np.array([0.5]))[0] == 0.0
    assert _two_rule_system(default=0.3)(np.array([0.5]))[0] == 0.3
    assert np.array_equal(system.activations(np.array([0.5])), [[0.0, 0.0]])


def test_activations_are_inspectable_per_rule():
    flc = pd_flc(centres_from_ratios(1.0, 2 / 3, 0.5), *[centres_from_ratios(1.0, 2 / 3, 0.5)] * 2)
    alpha = flc.activations(np.array([0.0, 1 / 6]), np.array([0.0, 0.0]))
    assert alpha.shape == (2, 49)
    z_z = 3 * 7 + 3  # row Z, column Z
    assert alpha[0, z_z] == 1.0 and alpha[0].sum() == 1.0
    assert alpha[1, z_z] == pytest.approx(0.5) and alpha[1, 4 * 7 + 3] == pytest.approx(0.5)


def _random_centres(rng: np.random.Generator, n: int) -> np.ndarray:
    return centres_from_ratios(
        rng.uniform(0.4, 1, n), rng.uniform(0.2, 0.9, n), rng.uniform(0.2, 0.9, n)
    )


@pytest.mark.parametrize("and_op", ["min", "prod"])
@pytest.mark.parametrize("method", ["centroid", "bisector", "mom", "weighted_average"])
def test_batch_with_per_item_params_equals_item_by_item(and_op, method):
    rng = np.random.default_rng(3)
    b = 6
    cs = [_random_centres(rng, b) for _ in range(3)]
    e, de = rng.uniform(-1.2, 1.2, (2, b))

    def build(c):
        flc = pd_flc(*c, and_op=and_op)
        return Mamdani(flc.inputs, flc.output, flc.rules, and_op=and_op, defuzz=method, default=0.0)

    batched = build(cs)(e, de)
    single = [
        build([c[i : i + 1] for c in cs])(e[i : i + 1], de[i : i + 1], path="general")[0]
        for i in range(b)
    ]
    assert np.allclose(batched, single, atol=1e-12)
    shared = build([c[:1] for c in cs])(e, de)
    assert not np.allclose(batched, shared, atol=1e-3)  # per-item parameters really matter


@pytest.mark.parametrize("and_op", ["min", "prod"])
@pytest.mark.parametrize("per_item", [False, True])
@pytest.mark.parametrize("path", ["fast", "tables"])  # min: the partition path, then tables
def test_fast_path_equals_general_path(and_op, per_item, path):
    rng = np.random.default_rng(7)
    n = 3000
    cs = [_random_centres(rng, n if per_item else 1) for _ in range(3)]
    flc = pd_flc(*cs, and_op=and_op)
    e, de = rng.uniform(-1.2, 1.2, (2, n))
    assert np.allclose(flc(e, de, path=path), flc(e, de, path="general"), atol=1e-8)


@pytest.mark.parametrize(
    ("path", "n_sets"),
    [("auto", 4), ("auto", 12), ("tables", 4)],  # partition: tables made at once / when needed
)
def test_fast_path_is_batch_invariant(path, n_sets):
    """Each item gives bit-identically what it gives alone (B = 1), whatever the rest of the
    batch: other items, other parameter sets, the batch size."""
    rng = np.random.default_rng(5)
    sets = [_random_centres(rng, n_sets) for _ in range(3)]
    pick = rng.integers(0, n_sets, 500)  # 500 items drawn from the parameter sets
    e, de = rng.uniform(-1.2, 1.2, (2, 500))
    together = pd_flc(*[c[pick] for c in sets])(e, de, path=path)
    for i in range(0, 500, 25):
        alone = pd_flc(*[c[pick[i : i + 1]] for c in sets])
        assert np.array_equal(alone(e[i : i + 1], de[i : i + 1], path=path), together[i : i + 1])
    shared = pd_flc(*[c[:1] for c in sets])
    assert np.array_equal(shared(e[pick == 0], de[pick == 0], path=path), together[pick == 0])
    # a long batch: np.interp then precomputes its slopes, and the results must not change
    x = rng.uniform(-1, 1, (2, 40_000))
    assert np.array_equal(
        shared(*x, path=path)[::4000],
        [shared(*x[:, i : i + 1], path=path)[0] for i in range(0, 40_000, 4000)],
    )


@pytest.mark.parametrize("c3", [1.0, 0.7])  # c3 = 1: NB and PB have no core
def test_partition_path_at_breakpoints_and_outside_the_universe(c3):
    """At label centres, midpoints, the universe's ends and beyond: as the grid, B=1 as batched."""
    c = centres_from_ratios(c3, 0.6, 0.4)
    flc = pd_flc(c, c, centres_from_ratios(1.0, 2 / 3, 0.5))
    c1, c2, _ = c[0]
    points = np.array([-1.5, -1, -c3, -(c2 + c3) / 2, -c2, -c1, -c1 / 2, 0.0, c1, c2, c3, 1, 9])
    e, de = (a.ravel() for a in np.meshgrid(points, points))
    fast = flc(e, de)
    assert np.allclose(fast, flc(e, de, path="general"), atol=1e-8)
    assert np.array_equal(fast, [flc(e[i : i + 1], de[i : i + 1])[0] for i in range(len(e))])
    assert np.isnan(flc(np.array([np.nan, 0.0]), np.zeros(2))).tolist() == [True, False]


def test_partition_path_with_an_incomplete_rule_base():
    """The avoidance layer's inputs (shoulders reaching past [0, 1]) and rules missing: where
    none fires the default comes out, as on the grid; elsewhere the same values."""
    system = incomplete_avoidance_system()
    assert system.fast_path == "partition"
    x = np.random.default_rng(8).uniform(-0.2, 1.2, (2, 4000))
    fast = system(*x)
    assert np.allclose(fast, system(*x, path="general"), atol=1e-8)
    assert np.count_nonzero(fast == 0.25) > 100  # e.g. both Medium: no rule


def test_which_fast_path():
    c = centres_from_ratios(1.0, 2 / 3, 0.5)
    assert pd_flc(c, c, c).fast_path == "partition"
    assert pd_flc(*[_random_centres(np.random.default_rng(2), 9)] * 3).fast_path == "partition"
    assert pd_flc(c, c, c, and_op="prod").fast_path == "tables"  # needs the min AND
    assert _two_rule_system().fast_path == "tables"  # one input
    flc = pd_flc(c, c, c)
    assert Mamdani(flc.inputs, flc.output, flc.rules, defuzz="mom").fast_path is None


def test_fast_path_with_gaussian_inputs_many_labels_active():
    g = np.linspace(-1, 1, 5)
    var = Variable("x", -1, 1, {f"L{i}": MF.make("gauss", c, 0.4) for i, c in enumerate(g)})
    out = Variable(
        "u", -1, 1, {f"L{i}": MF.make("tri", c - 0.5, c, c + 0.5) for i, c in enumerate(g)}
    )
    rules = RuleBase.from_rules(
        [((f"L{i}",), f"L{4 - i}") for i in range(5)], [var.labels], out.labels
    )
    system = Mamdani([var], out, rules)
    x = np.random.default_rng(1).uniform(-1, 1, 500)
    assert np.allclose(system(x, path="fast"), system(x, path="general"), atol=1e-8)


def test_fast_path_refused_for_grid_defuzzifiers():
    flc = pd_flc(*[centres_from_ratios(1.0, 2 / 3, 0.5)] * 3)
    system = Mamdani(flc.inputs, flc.output, flc.rules, defuzz="bisector")
    with pytest.raises(ValueError, match="no fast path"):
        system(np.zeros(2), np.zeros(2), path="fast")
