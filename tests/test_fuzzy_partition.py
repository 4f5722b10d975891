"""The partition path's kernel as compiled callers use it: item by item, tables built lazily."""

from __future__ import annotations

import numpy as np
from fapf_plugins.planners.avoidance import distance_variable

from fapf_core.fuzzy.inference import Mamdani
from fapf_core.fuzzy.membership import MF
from fapf_core.fuzzy.partition import MISSING, PartitionCentroid, partition_value
from fapf_core.fuzzy.pd import centres_from_ratios, pd_flc
from fapf_core.fuzzy.rules import RuleBase
from fapf_core.fuzzy.variables import Variable
from fapf_core.jit import kernel


@kernel
def _each(packed, x0, x1):
    """What a compiled caller does: partition_value per item inside its own kernel."""
    out = np.empty(len(x0))
    for b in range(len(x0)):
        out[b] = partition_value(packed, x0[b], x1[b], b)
    return out


def _partition(system: Mamdani) -> PartitionCentroid:
    assert system.partition is not None
    return system.partition


def _per_item_flc(n: int) -> Mamdani:
    """An FLC whose e, de and u centres differ per item (n parameter groups)."""
    rng = np.random.default_rng(6)
    ratios = rng.uniform([0.4, 0.2, 0.2], [1.0, 0.9, 0.9], (3, n, 3))
    return pd_flc(*(centres_from_ratios(*r.T) for r in ratios))


def incomplete_avoidance_system() -> Mamdani:
    """Three rules over the avoidance layer's inputs: where none fires, the default 0.25."""
    out = Variable(
        "risk",
        0.0,
        1.0,
        {f"L{i}": MF.make("tri", c - 0.5, c, c + 0.5) for i, c in enumerate((0.0, 0.5, 1.0))},
    )
    rules = [(("Near", "Near"), "L2"), (("Near", "Far"), "L1"), (("Far", "Medium"), "L0")]
    labels = ("Near", "Medium", "Far")
    base = RuleBase.from_rules(rules, (labels, labels), out.labels, complete=False)
    inputs = [distance_variable("front"), distance_variable("side")]
    return Mamdani(inputs, out, base, default=0.25)


def test_kernel_item_by_item_equals_the_batch_call():
    """Per-item parameters (tables made at once) and a rule base with empty sets."""
    rng = np.random.default_rng(1)
    for system, lo, hi in (
        (_per_item_flc(4), -1.2, 1.2),
        (incomplete_avoidance_system(), -0.2, 1.2),
    ):
        x0, x1 = rng.uniform(lo, hi, (2, 4))
        batch = system(x0, x1)
        assert np.array_equal(_each(_partition(system).packed, x0, x1), batch)
        x0[1], x1[2] = np.nan, np.nan  # a NaN input gives NaN, only for its item
        out = _each(_partition(system).packed, x0, x1)
        assert np.isnan(out).tolist() == [False, True, True, False]
        assert np.array_equal(out[[0, 3]], batch[[0, 3]])


def test_missing_tables_are_built_on_demand():
    """Many parameter groups: an item's tables are made when the caller asks, after MISSING."""
    system = _per_item_flc(40)
    partition = _partition(system)
    x0, x1 = np.full(40, 0.3), np.full(40, -0.1)
    assert np.all(_each(partition.packed, x0, x1) == MISSING)
    partition.build(np.array([7]))
    out = _each(partition.packed, x0, x1)
    assert np.count_nonzero(out != MISSING) == 1 and out[7] != MISSING
    expected = _per_item_flc(40)(x0, x1)  # the Python call builds what it misses itself
    assert np.array_equal(out[7], expected[7])
    assert np.array_equal(system(x0, x1), expected)
