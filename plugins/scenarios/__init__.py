"""Built-in scenario sources: BARN and MovingAI benchmark maps."""

from fapf_core.hookspecs import hookimpl

from .barn import BarnSource
from .movingai import MovingAISource


@hookimpl
def fapf_scenario_sources() -> list[type]:
    return [BarnSource, MovingAISource]
