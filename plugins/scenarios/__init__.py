"""Built-in scenario sources (benchmark map collections)."""

from fapf_core.hookspecs import hookimpl


@hookimpl
def fapf_scenario_sources() -> list[type]:
    return []
