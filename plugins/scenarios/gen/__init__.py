"""Generated worlds: seeded families of scenarios, ``gen:<family>:<index or range>``.

``gen:crossing:0-199`` names worlds 0..199 of the crossing-traffic family.  World k of a family
is drawn from the seed sequence (seed, family, k) alone, so it is the same on every machine and
run, whatever range names it.  The robot (footprint, margin) and the budget are set in
``[sources.gen]``, each family in its own table ``[sources.gen.<family>]``.  Every world is a
validated Scenario whose start and goal keep footprint + margin from every obstacle.
"""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np
from pydantic import Field

from fapf_core.errors import ConfigError, did_you_mean
from fapf_core.params import Params, param
from fapf_core.scenario import Scenario
from fapf_core.study.sources import ScenarioSource, parse_range

from . import clutter, corridor, crossing, trap
from .clutter import Params as ClutterParams
from .common import to_scenario
from .corridor import Params as CorridorParams
from .crossing import Params as CrossingParams
from .trap import Params as TrapParams

FAMILIES = {"crossing": crossing, "trap": trap, "corridor": corridor, "clutter": clutter}


def _table(model: type[Params]) -> Any:
    """A family's settings table (its defaults), described by its model's docstring."""
    return Field(model(), description=model.__doc__)


class GenParams(Params):
    seed: int = param(0, lo=0, hi=2**31, description="world k of a family: seeds (seed, family, k)")
    footprint: float = param(0.3, lo=0.01, hi=2, unit="m", description="robot radius")
    margin: float = param(
        0.1, lo=0, hi=2, unit="m", description="clearance beyond the footprint at start and goal"
    )
    goal_tolerance: float = param(0.3, lo=0.01, hi=5, unit="m", description="success radius")
    heading_noise: float = param(
        0.0, lo=0, hi=180, unit="deg", description="start heading: the family's +- this"
    )
    time_base: float = param(30.0, lo=0, hi=10_000, unit="s", description="time limit, fixed")
    seconds_per_metre: float = param(
        8.0, lo=0.1, hi=1000, unit="s/m", description="time limit, per metre of the route"
    )
    crossing: CrossingParams = _table(CrossingParams)
    trap: TrapParams = _table(TrapParams)
    corridor: CorridorParams = _table(CorridorParams)
    clutter: ClutterParams = _table(ClutterParams)


class GenSource(ScenarioSource):
    name = "gen"
    summary = (
        "generated worlds gen:<family>:<index or range> (gen:crossing:0-199); settings of a "
        "family in [sources.gen.<family>], pairs (low, high) being ranges each world draws from"
    )
    Params = GenParams

    def scenarios(self, spec: str) -> list[tuple[str, Scenario]]:
        family, colon, indices = spec.partition(":")
        if family not in FAMILIES:
            raise ConfigError(
                "gen",
                family,
                f"unknown family{did_you_mean(family, FAMILIES)}; families: {', '.join(FAMILIES)}",
            )
        if not colon:
            raise ConfigError("gen", spec, f"expected gen:{family}:<index or range>, e.g. 0-199")
        return [
            (f"gen:{family}:{k}", self.world(family, k))
            for k in parse_range(indices, f"gen:{family}")
        ]

    def world(self, family: str, k: int) -> Scenario:
        """World k of a family, from the seed sequence (seed, family, k)."""
        p = self.params
        rng = np.random.default_rng([p.seed, zlib.crc32(family.encode()), k])
        layout = FAMILIES[family].layout(rng, getattr(p, family), p.footprint, p.margin)
        heading = layout.heading + np.radians(p.heading_noise) * (2 * rng.random() - 1)
        budget = p.time_base + p.seconds_per_metre * layout.route
        return to_scenario(layout, f"gen:{family}:{k}", heading, budget, p.goal_tolerance, p.seed)
