"""Every hook a fapf plugin can implement. Each returns a list of plugin classes of one kind."""

from __future__ import annotations

import pluggy

PROJECT = "fapf"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)

#: hook name -> the kind of plugin it returns
KINDS: dict[str, str] = {
    "fapf_planners": "planner",
    "fapf_controllers": "controller",
    "fapf_optimizers": "optimizer",
    "fapf_robots": "robot",
    "fapf_scenario_sources": "scenario_source",
    "fapf_executors": "executor",
}


@hookspec
def fapf_planners() -> list[type]:
    """Return planner classes (subclasses of fapf_core.Planner)."""


@hookspec
def fapf_controllers() -> list[type]:
    """Return controller classes (subclasses of fapf_core.Controller)."""


@hookspec
def fapf_optimizers() -> list[type]:
    """Return optimiser classes (subclasses of fapf_core.Optimizer)."""


@hookspec
def fapf_robots() -> list[type]:
    """Return robot classes (subclasses of fapf_core.Robot)."""


@hookspec
def fapf_scenario_sources() -> list[type]:
    """Return scenario-source classes: they turn a reference like 'barn:12' into scenarios."""


@hookspec
def fapf_executors() -> list[type]:
    """Return executor classes: they run study trials in-process, in a pool or on a cluster."""
