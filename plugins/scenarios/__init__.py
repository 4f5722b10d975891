"""Built-in scenario sources: BARN and MovingAI benchmark maps, generated worlds."""

from fapf_core.hookspecs import hookimpl

from .barn import BarnSource
from .gen import GenSource
from .movingai import MovingAISource


@hookimpl
def fapf_scenario_sources() -> list[type]:
    return [BarnSource, MovingAISource, GenSource]
