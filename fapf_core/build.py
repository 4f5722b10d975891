"""Build plugins by name from parameter mappings (and run a batch of them), and parse
`name=value` overrides."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .episode import EpisodeResult, LoopSettings, run_episode
from .errors import ConfigError, did_you_mean
from .registry import get_registry
from .scenario import Scenario
from .tomlio import read_toml

ROLES = ("robot", "planner", "controller")


def parse_value(text: str) -> Any:
    """A TOML literal (number, bool, array, quoted string), else the bare text as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_overrides(items: Sequence[str], option: str = "--set") -> dict[str, dict[str, Any]]:
    """['planner.zeta=2', 'robot.payload_mass=50'] -> {'planner': {'zeta': 2}, ...}."""
    out: dict[str, dict[str, Any]] = {role: {} for role in ROLES}
    for item in items:
        key, sep, value = item.partition("=")
        role, dot, name = key.strip().partition(".")
        if not sep or not dot or not name:
            raise ConfigError(option, item, "expected ROLE.NAME=VALUE, e.g. planner.zeta=2")
        if role not in out:
            raise ConfigError(
                option,
                item,
                f"unknown role {role!r}{did_you_mean(role, ROLES)}; roles: {', '.join(ROLES)}",
            )
        out[role][name] = parse_value(value.strip())
    return out


def load_params_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """Read a parameter file (as `fapf tune` writes it): per role, a plugin name and its params.

    Layout: ``[controller] name = "pid"`` and ``[controller.params] kp_velocity = 3.1``; other
    tables (such as ``[provenance]``) are kept by the file but ignored here.
    """
    path = Path(path)
    data = read_toml(path)
    out: dict[str, dict[str, Any]] = {}
    for role in ROLES:
        table = data.get(role)
        if table is None:
            continue
        if not isinstance(table, Mapping) or not isinstance(table.get("params", {}), Mapping):
            raise ConfigError(str(path), role, "expected a table with 'name' and a 'params' table")
        unknown = set(table) - {"name", "params"}
        if unknown:
            raise ConfigError(
                str(path),
                f"{role}.{sorted(unknown)[0]}",
                "unknown key; a role table holds 'name' and 'params'",
            )
        out[role] = {"name": table.get("name"), "params": dict(table.get("params", {}))}
    if not out:
        found = ", ".join(data) or "nothing"
        raise ConfigError(
            str(path),
            "",
            f"not a parameter file: it holds {found}; expected one or more of "
            f"{', '.join(f'[{role}]' for role in ROLES)} (as `fapf tune` writes them)",
        )
    return out


def make(
    kind: str,
    name: str,
    params: Mapping[str, Any] | Sequence[Mapping[str, Any]] | None = None,
    *,
    seed: int | Sequence[int] = 0,
) -> Any:
    """Instantiate plugin `name` of `kind` with one or B parameter mappings."""
    cls = get_registry().get(kind, name)
    return cls(params, seed=seed)


def rollout(
    scenario: Scenario,
    plugins: Mapping[str, str],
    params: Mapping[str, Sequence[Mapping[str, Any]]],
    seeds: Sequence[int],
    settings: LoopSettings,
) -> EpisodeResult:
    """Make each role's plugin (`plugins`: role -> name) for a batch, one parameter mapping and
    seed per episode, run the batch and release the robot."""
    robot, planner, controller = (
        make(role, plugins[role], list(params[role]), seed=list(seeds)) for role in ROLES
    )
    try:
        return run_episode(scenario, robot, planner, controller, settings)
    finally:
        robot.close()
