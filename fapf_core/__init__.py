"""fapf: a plugin-based research framework for mobile-robot path planning and motion control."""

from importlib.metadata import PackageNotFoundError, version
from typing import Any

from .episode import EpisodeResult, LoopSettings, run_episode
from .errors import ConfigError, FapfError, PluginError, PluginWarning
from .interfaces import (
    Command,
    Compiled,
    Context,
    Controller,
    Observation,
    Optimizer,
    OptimizeResult,
    Planner,
    Reference,
    Robot,
    RobotSpec,
    Truth,
)
from .params import Params, param
from .scenario import Scenario, load_scenario

_STORE = ("load_frames", "load_study", "load_trajectories")  # need pandas: imported when used


def __getattr__(name: str) -> Any:
    if name in _STORE:
        from .study import store

        return getattr(store, name)
    raise AttributeError(f"module 'fapf_core' has no attribute {name!r}")


try:
    __version__ = version("fapf")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "Command",
    "Compiled",
    "ConfigError",
    "Context",
    "Controller",
    "EpisodeResult",
    "FapfError",
    "LoopSettings",
    "Observation",
    "OptimizeResult",
    "Optimizer",
    "Params",
    "Planner",
    "PluginError",
    "PluginWarning",
    "Reference",
    "Robot",
    "RobotSpec",
    "Scenario",
    "Truth",
    "load_scenario",
    "load_frames",
    "load_study",
    "load_trajectories",
    "param",
    "run_episode",
]
