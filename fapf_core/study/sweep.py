"""Parameter variations of a study: grid axes (product), zip groups (lock-step) and samples.

The variations of a scheme are the product of the study's sweep and the scheme's own sweep;
within one sweep, every grid axis, every zip group and the sample set are product axes.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..limits import MAX_TRIALS
from .model import Distribution, Sample, Sweep

#: one variation: role.name -> value, and role.name -> key path prefix that set it
Variation = tuple[dict[str, Any], dict[str, str]]


def flatten(table: dict[str, Any], is_leaf: Any, prefix: str = "") -> dict[str, Any]:
    """{'robot': {'payload_mass': [0, 50]}} -> {'robot.payload_mass': [0, 50]}."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict) and not is_leaf(value):
            out.update(flatten(value, is_leaf, name))
        else:
            out[name] = value
    return out


def is_distribution(value: dict) -> bool:
    return bool(set(value) & set(Distribution.model_fields))


def draw(dist: Distribution, rng: np.random.Generator) -> Any:
    """One value from a sample axis (Python scalars, so they validate and hash cleanly)."""
    if dist.uniform is not None:
        return float(rng.uniform(*dist.uniform))
    if dist.log_uniform is not None:
        lo, hi = dist.log_uniform
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    if dist.integers is not None:
        return int(rng.integers(dist.integers[0], dist.integers[1] + 1))
    assert dist.choice is not None
    return dist.choice[int(rng.integers(len(dist.choice)))]


def _sample_axis(sample: Sample, where: str) -> list[Variation]:
    rng = np.random.default_rng(sample.seed)
    keys = sorted(sample.params)
    rows = []
    for _ in range(sample.n):
        values = {key: draw(sample.params[key], rng) for key in keys}
        rows.append((values, {key: f"{where}.sample.params" for key in keys}))
    return rows


def _axes(sweep: Sweep, where: str, file: str) -> list[list[Variation]]:
    axes: list[list[Variation]] = []
    for key, values in flatten(sweep.grid, lambda v: False).items():
        if not isinstance(values, list) or not values:
            raise ConfigError(file, f"{where}.grid.{key}", "expected a non-empty list of values")
        axes.append([({key: v}, {key: f"{where}.grid"}) for v in values])
    for i, group in enumerate(sweep.zip):
        flat = flatten(group, lambda v: False)
        lengths = {len(v) if isinstance(v, list) else -1 for v in flat.values()}
        if len(lengths) != 1 or -1 in lengths or 0 in lengths:
            raise ConfigError(
                file, f"{where}.zip[{i}]", "every key needs a non-empty list, all of one length"
            )
        n = lengths.pop()
        axes.append(
            [
                ({k: v[j] for k, v in flat.items()}, dict.fromkeys(flat, f"{where}.zip[{i}]"))
                for j in range(n)
            ]
        )
    if sweep.sample is not None:
        axes.append(_sample_axis(sweep.sample, where))
    return axes


def variations(study: Sweep, scheme: Sweep, label: str, file: str) -> list[Variation]:
    """Every combination of the study's and the scheme's sweep axes ([{}] when none)."""
    axes = _axes(study, "sweep", file) + _axes(scheme, f"schemes.{label}.sweep", file)
    combinations = math.prod(len(axis) for axis in axes)
    if combinations > MAX_TRIALS:
        sizes = " x ".join(str(len(axis)) for axis in axes)
        raise ConfigError(
            file,
            f"schemes.{label}",
            f"the sweep makes {sizes} = {combinations:,} combinations; at most {MAX_TRIALS:,}",
        )
    out = []
    for combo in itertools.product(*axes):
        values: dict[str, Any] = {}
        where: dict[str, str] = {}
        for v, w in combo:
            overlap = set(values) & set(v)
            if overlap:
                key = sorted(overlap)[0]
                raise ConfigError(file, w[key], f"{key} is swept twice (also in {where[key]})")
            values.update(v)
            where.update(w)
        out.append((values, where))
    return out
