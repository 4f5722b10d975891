"""Public conformance check: does a plugin class honour its interface and fapf's promises?

Used by the test suite on every registered plugin, and by plugin authors on their own:
``check_plugin("planner", MyPlanner)`` raises ConformanceError listing every problem.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .episode import EpisodeResult, LoopSettings, run_episode
from .errors import FapfError
from .params import describe
from .registry import BASES, get_registry
from .scenario import Scenario, parse_scenario

#: partners used when checking a plugin of one role
PARTNERS = {"robot": "sim", "planner": "mapf", "controller": "pid"}

CHECK_SCENARIO: dict[str, Any] = {
    "name": "conformance",
    "description": "a short run past one obstacle",
    "bounds": [-2.0, -3.0, 8.0, 3.0],
    "time_limit": 6.0,
    "start": {"pose": [0.0, 0.0, 0.0]},
    "goal": {"position": [6.0, 0.2]},
    "circles": [{"center": [2.5, 0.3], "radius": 0.4}],
}


class ConformanceError(FapfError, AssertionError):
    """A plugin breaks its interface; the message lists each problem."""


def _declaration_problems(kind: str, cls: Any) -> list[str]:
    problems = []
    if not issubclass(cls, BASES[kind]):
        problems.append(f"not a subclass of {BASES[kind].__name__}")
    name, summary = getattr(cls, "name", ""), getattr(cls, "summary", "")
    if not isinstance(name, str) or not name.isidentifier():
        problems.append(f"name {name!r} must be an identifier-like string")
    if not summary or "\n" in summary:
        problems.append("summary must be one non-empty line")
    try:
        cls.Params()
    except Exception as exc:
        problems.append(f"Params() with defaults fails: {exc}")
        return problems
    for spec in describe(cls.Params):
        if not spec.description:
            problems.append(f"parameter {spec.name!r} has no description")
        if spec.tunable and (spec.lo is None or spec.hi is None):
            problems.append(f"tunable parameter {spec.name!r} needs bounds")
    return problems


def _episode(
    roles: dict[str, type], batch: int, seed: list[int], scenario: Scenario
) -> EpisodeResult:
    built = {role: cls([{}] * batch, seed=seed) for role, cls in roles.items()}
    return run_episode(
        scenario, built["robot"], built["planner"], built["controller"], LoopSettings(record=True)
    )


def _same(a: EpisodeResult, b: EpisodeResult, index_a: int = 0, index_b: int = 0) -> bool:
    keys = ("pose", "command", "ir")
    ta, tb = a.trajectory, b.trajectory
    if a.end_step[index_a] != b.end_step[index_b]:
        return False
    end = int(a.end_step[index_a])
    return all(np.array_equal(ta[k][:end, index_a], tb[k][:end, index_b]) for k in keys)


def _behaviour_problems(kind: str, cls: Any) -> list[str]:
    reg = get_registry()
    roles = {role: reg.get(role, name) for role, name in PARTNERS.items()}
    roles[kind] = cls
    scenario = parse_scenario(CHECK_SCENARIO, "conformance scenario")
    problems = []
    try:
        first = _episode(roles, 2, [3, 4], scenario)
    except Exception as exc:
        return [f"an episode with it raised {type(exc).__name__}: {exc}"]
    tr = first.trajectory
    for key in ("v_ref", "theta_ref", "command"):
        if not np.all(np.isfinite(tr[key])):
            problems.append(f"{key} has non-finite values")
    if tr["v_ref"].shape[1:] != (2,) or tr["command"].shape[1:] != (2, 2):
        problems.append("reference/command shapes must be (B,) and (B, 2)")
    if not _same(first, _episode(roles, 2, [3, 4], scenario), 1, 1):
        problems.append("same seed did not give an identical episode")
    if not _same(first, _episode(roles, 1, [4], scenario), 1, 0):
        problems.append("episode 1 of a batch differs from the same episode run alone")
    return problems


def check_plugin(kind: str, cls: Any) -> None:
    """Raise ConformanceError unless `cls` is a well-formed, deterministic, batch-safe plugin."""
    problems = _declaration_problems(kind, cls)
    if not problems and kind in PARTNERS and not getattr(cls, "requires_hardware", False):
        problems = _behaviour_problems(kind, cls)
    if problems:
        raise ConformanceError(f"{kind} {getattr(cls, 'name', cls)!r}: " + "; ".join(problems))
