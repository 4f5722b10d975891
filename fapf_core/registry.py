"""Plugin discovery: every `fapf` entry point is loaded into one pluggy manager, built-ins too.

Set FAPF_PLUGINS to a comma-separated list of distribution names to load only those
(for example ``FAPF_PLUGINS=fapf`` to run with the built-ins alone).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from functools import cache
from importlib.metadata import Distribution, EntryPoint, entry_points
from typing import Any

import pluggy

from . import hookspecs
from .errors import PluginWarning, unknown_name
from .interfaces import Controller, Optimizer, Planner, Robot
from .study.executor import Executor
from .study.sources import ScenarioSource

BASES: dict[str, type] = {
    "planner": Planner,
    "controller": Controller,
    "optimizer": Optimizer,
    "robot": Robot,
    "executor": Executor,
    "scenario_source": ScenarioSource,
}


@dataclass(frozen=True)
class PluginInfo:
    """One registered plugin class and where it came from."""

    kind: str
    name: str
    cls: Any  # a plugin class of `kind`
    distribution: str
    version: str

    @property
    def summary(self) -> str:
        return str(getattr(self.cls, "summary", ""))


def _dist(ep: EntryPoint) -> tuple[str, str]:
    dist: Distribution | None = getattr(ep, "dist", None)
    if dist is None:
        return "unknown", "?"
    return dist.metadata["Name"], dist.version


def _check_class(kind: str, cls: object) -> str | None:
    """Why `cls` is not a valid plugin of `kind`, or None when it is."""
    base = BASES.get(kind)
    if not isinstance(cls, type):
        return f"returned {cls!r}, not a class"
    if base is not None and not issubclass(cls, base):
        return f"{cls.__name__} is not a subclass of fapf_core.{base.__name__}"
    for attr in ("name", "summary", "Params"):
        if not hasattr(cls, attr):
            return f"{cls.__name__} has no {attr!r}"
    return None


class Registry:
    """All plugins by kind and name, built from the entry points once per process."""

    def __init__(self) -> None:
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        self.plugins: dict[str, dict[str, PluginInfo]] = {k: {} for k in hookspecs.KINDS.values()}

    def load_entry_points(self, only: set[str] | None = None) -> None:
        """Import every `fapf` entry point; a failing one is a warning naming its distribution."""
        origin: dict[str, tuple[str, str]] = {}
        for ep in entry_points(group=hookspecs.PROJECT):
            dist, version = _dist(ep)
            if only is not None and dist not in only:
                continue
            plugin_name = f"{dist}:{ep.name}"
            try:
                self.pm.register(ep.load(), name=plugin_name)
            except Exception as exc:  # a third-party import may raise anything
                warnings.warn(
                    f"fapf plugin {ep.name!r} from distribution {dist!r} skipped: "
                    f"cannot load {ep.value!r}: {type(exc).__name__}: {exc}",
                    PluginWarning,
                    stacklevel=2,
                )
                continue
            origin[plugin_name] = (dist, version)
        self._collect(origin)

    def _collect(self, origin: dict[str, tuple[str, str]]) -> None:
        """Call each hook implementation on its own, so one failure stays with its plugin."""
        for hook_name, kind in hookspecs.KINDS.items():
            for impl in reversed(getattr(self.pm.hook, hook_name).get_hookimpls()):
                dist, version = origin.get(impl.plugin_name, ("local", "?"))
                try:
                    classes = list(impl.function())
                except Exception as exc:
                    warnings.warn(
                        f"fapf plugin {impl.plugin_name!r} from distribution {dist!r}: "
                        f"{hook_name}() failed: {type(exc).__name__}: {exc}",
                        PluginWarning,
                        stacklevel=3,
                    )
                    continue
                for cls in classes:
                    self.add(kind, cls, dist, version)

    def add(self, kind: str, cls: type, dist: str = "local", version: str = "?") -> None:
        """Register one class; refuse (with a warning) a bad class or a taken name."""
        problem = _check_class(kind, cls)
        name = getattr(cls, "name", "?")
        if problem is None and name in self.plugins[kind]:
            other = self.plugins[kind][name]
            problem = (
                f"{kind} name {name!r} is already taken by distribution {other.distribution!r}"
            )
        if problem is not None:
            warnings.warn(
                f"fapf {kind} from distribution {dist!r} skipped: {problem}",
                PluginWarning,
                stacklevel=3,
            )
            return
        self.plugins[kind][name] = PluginInfo(kind, name, cls, dist, version)

    def get(self, kind: str, name: str) -> Any:
        """The class of plugin `name` of `kind`, or an error listing the available ones."""
        try:
            return self.plugins[kind][name].cls
        except KeyError:
            raise unknown_name(kind, name, self.plugins.get(kind, {})) from None

    def names(self, kind: str) -> list[str]:
        return sorted(self.plugins[kind])

    def all(self) -> list[PluginInfo]:
        return [info for kind in self.plugins.values() for info in kind.values()]


@cache
def get_registry() -> Registry:
    """The process-wide registry, loaded lazily on first use."""
    reg = Registry()
    only = os.environ.get("FAPF_PLUGINS")
    reg.load_entry_points({s.strip() for s in only.split(",")} if only else None)
    return reg


def get_plugin(kind: str, name: str) -> Any:
    """Shortcut: the class of a registered plugin."""
    return get_registry().get(kind, name)
