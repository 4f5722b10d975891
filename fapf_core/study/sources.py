"""Scenario references in a study: built-in names, TOML paths, or `source:spec` from a plugin.

A scenario source (hook `fapf_scenario_sources`) turns a spec such as ``barn:0-149`` or
``movingai:maze-32-32-2:5`` into Scenario models.  Its settings come from the study's
``[sources.<name>]`` table, validated by the source's own `Params` model.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from ..errors import ConfigError, did_you_mean
from ..params import Params, build_params
from ..scenario import Scenario, builtin_scenarios, load_scenario

if TYPE_CHECKING:
    from ..registry import Registry


def default_data_root() -> Path:
    """$FAPF_DATA, else ../shared/data beside the source tree (where the project keeps datasets)."""
    env = os.environ.get("FAPF_DATA")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3] / "shared" / "data"


def parse_range(text: str, source: str) -> list[int]:
    """'3' -> [3]; '0-149' -> [0..149]; '1,4,7-9' -> [1, 4, 7, 8, 9]."""
    out: list[int] = []
    try:
        for part in text.split(","):
            lo, dash, hi = part.strip().partition("-")
            out.extend(range(int(lo), int(hi) + 1) if dash else [int(lo)])
    except ValueError:
        raise ConfigError(source, text, "expected an index or range such as 0-149") from None
    return out


class ScenarioSource(ABC):
    """Base of scenario-source plugins: a name (the reference prefix) and a settings model."""

    kind: ClassVar[str] = "scenario_source"
    name: ClassVar[str]
    summary: ClassVar[str]
    Params: ClassVar[type[Params]]

    def __init__(self, params: Any, base: Path) -> None:
        self.params, self.base = params, base  # base: folder of the study file

    def data_path(self, configured: str, folder: str) -> Path:
        """A configured path (relative to the study file), else <data root>/<folder>."""
        if configured:
            path = Path(configured)
            return path if path.is_absolute() else self.base / path
        return default_data_root() / folder

    @abstractmethod
    def scenarios(self, spec: str) -> list[tuple[str, Scenario]]:
        """(label, scenario) pairs for the part of the reference after 'name:'."""


def _registry() -> Registry:
    """The plugin registry, imported when first needed: it imports ScenarioSource from here."""
    from ..registry import get_registry

    return get_registry()


def _source_names() -> list[str]:
    return _registry().names("scenario_source")


def resolve_scenarios(
    refs: list[str], settings: Mapping[str, Mapping[str, Any]], base: Path, file: str
) -> list[tuple[str, Scenario]]:
    """Every (label, scenario) the study's `scenarios` list names, in order."""
    sources = _source_names()
    for name in settings:
        if name not in sources:
            raise ConfigError(
                file,
                f"sources.{name}",
                f"unknown scenario source{did_you_mean(name, sources)}; "
                f"installed: {', '.join(sources) or '(none)'}",
            )
    out: list[tuple[str, Scenario]] = []
    for i, ref in enumerate(refs):
        out.extend(_resolve(ref, settings, base, file, f"study.scenarios[{i}]"))
    return out


def load_scenarios(ref: str, option: str = "--scenario") -> list[Scenario]:
    """The scenarios one reference names on the command line (`fapf run`, `fapf tune`): a
    built-in name, a TOML file, or `source:spec` with the source's default settings (so
    ``barn:0-9`` reads $FAPF_DATA/barn); errors name `option` and the reference."""
    return [scenario for _, scenario in _resolve(ref, {}, Path.cwd(), option, ref)]


def _resolve(
    ref: str, settings: Mapping[str, Mapping[str, Any]], base: Path, file: str, key: str
) -> list[tuple[str, Scenario]]:
    """(label, scenario) pairs of one reference; errors name `file` and `key`."""
    prefix, colon, spec = ref.partition(":")
    if colon and prefix in _source_names():
        cls = _registry().get("scenario_source", prefix)
        params = build_params(cls.Params, settings.get(prefix), source=f"{file}: sources.{prefix}")
        try:
            return cls(params, base).scenarios(spec)
        except ConfigError as exc:
            reason = str(exc) if key == ref else f"{ref!r}: {exc}"  # name the reference once
            raise ConfigError(file, key, reason) from None
    return [(Path(ref).stem if ref.endswith(".toml") else ref, _load(ref, base, file, key))]


def _load(ref: str, base: Path, file: str, key: str) -> Scenario:
    """A built-in name or a TOML path (relative to the study file first)."""
    local = base / ref
    try:
        return load_scenario(local if local.exists() else ref)
    except ConfigError as exc:
        if ref in builtin_scenarios() or ref.endswith(".toml") or Path(ref).exists():
            raise ConfigError(file, key, str(exc)) from None
        choices = builtin_scenarios() + [f"{s}:…" for s in _source_names()]
        raise ConfigError(
            file,
            key,
            f"unknown scenario {ref!r}{did_you_mean(ref, choices)}; built-in: "
            f"{', '.join(builtin_scenarios())}; sources: {', '.join(_source_names()) or '(none)'}",
        ) from None
