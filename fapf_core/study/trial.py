"""One trial of a study, its stable id, and the grouping of trials into batched rollouts."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..registry import get_registry
from ..scenario import Scenario

ID_LENGTH = 16  # hex digits of sha256: collisions are negligible for any realistic study


@dataclass(frozen=True)
class Trial:
    """A fully resolved episode: plugins, every parameter (defaults included), scenario, seed."""

    trial_id: str
    index: int  # position in the study's expansion, for a stable row order
    scheme: str
    scenario_label: str
    scenario: Scenario
    plugins: dict[str, str]  # role -> plugin name
    params: dict[str, dict[str, Any]]  # role -> validated, JSON-compatible values
    seed: int
    variation: dict[str, Any]  # role.name -> value, the swept values only


def canonical(value: Any) -> str:
    """JSON with sorted keys: the same configuration always gives the same text."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True)


def trial_id(
    scheme: str,
    plugins: dict[str, str],
    params: dict[str, dict[str, Any]],
    scenario: Scenario,
    seed: int,
    loop: dict[str, Any],
) -> str:
    """Hash of everything that determines the episode, scenario content included."""
    config = {
        "scheme": scheme,
        "plugins": plugins,
        "params": params,
        "scenario": scenario.model_dump(mode="json"),
        "seed": seed,
        "loop": loop,
    }
    return hashlib.sha256(canonical(config).encode()).hexdigest()[:ID_LENGTH]


def batch_key(trial: Trial) -> str:
    """Trials with equal keys may share one rollout: same plugins, scenario and every
    non-numeric parameter (strings such as planner `knowledge` or robot `model`, tuples), and
    the numeric ones a plugin declares `batch_uniform` (the fuzzy controller's grid size)."""
    reg = get_registry()
    fixed = {
        role: {
            k: v
            for k, v in values.items()
            if not isinstance(v, (int, float, bool))
            or k in getattr(reg.get(role, trial.plugins[role]), "batch_uniform", ())
        }
        for role, values in trial.params.items()
    }
    scenario = trial.scenario.model_dump(mode="json")
    return canonical({"plugins": trial.plugins, "fixed": fixed, "scenario": scenario})


def group_trials(trials: Sequence[Trial], max_batch: int) -> list[list[Trial]]:
    """Split trials into batches of at most `max_batch`, balanced within each group."""
    groups: dict[str, list[Trial]] = {}
    for trial in trials:
        groups.setdefault(batch_key(trial), []).append(trial)
    batches: list[list[Trial]] = []
    for members in groups.values():
        n = -(-len(members) // max_batch)  # ceil
        size = -(-len(members) // n)
        batches.extend(members[i : i + size] for i in range(0, len(members), size))
    return batches
