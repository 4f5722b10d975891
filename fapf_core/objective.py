"""The tuning objective: run episodes for a batch of parameter points and score each point.

Score of one episode (lower is better), with weights w (`WEIGHTS` gives the defaults)::

    w_mse mse + w_time time + w_distance distance + w_collision collisions + w_failure (1 - success)

`mse` is the paper's PSO fitness, the mean squared velocity and azimuth tracking error
((m/s)^2 + rad^2, `fapf_core.metrics`); time is in s, distance in m, collisions counts contacts
and failure is 1 when the goal was not reached.  A point's fitness is the mean score over every
scenario x seed.  The failure and collision penalties are on by default: without them an
episode that crashes early has a short, small-error record and would look good.

Conditions (robust tuning): fixed parameters can take several values, e.g. the payload 0 and
50 kg of the paper's Table 5; every combination is a condition, and a point's fitness is the
mean over scenarios x conditions x seeds.

Adaptive capping (`cap`, off by default; after Hutter et al.'s ParamILS, 2009): once every
case (condition x seed) of a scenario has reached the goal, its episodes stop at `cap` times the
slowest case's fastest time so far, and an episode stopped there counts as a timeout.  The
batch of a swarm lasts as long as its slowest episode, so a few hopeless points no longer make
every iteration run to the scenario's time limit.  The price: a point slower than the cap is
scored as a failure although it might have arrived later.  An episode that ends within the cap
is the same as without it (the world's movers do not depend on the time limit).

Batching: N points x C conditions x S seeds run as one rollout of B = N C S episodes per
scenario (item (i C + c) S + s is point i in condition c with seed s).  On an executor with W
workers and K scenarios, each scenario's points are split into ceil(W / K) rollouts of
consecutive points, so that every worker has work but no batch is cut smaller than needed (a
step costs nearly as much for 32 episodes as for 64), and the rollouts are handed out longest
first (by the scenario's longest episode in the previous batch; at first its time limit), so
that a long scenario does not start last.  Episodes are bit-identical whatever else is in
their batch, so a point's fitness depends neither on the rest of the swarm nor on how the
rollouts were split or ordered.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .build import rollout
from .episode import LoopSettings
from .errors import ConfigError, did_you_mean
from .params import ParamSpec
from .scenario import Scenario
from .study.executor import Executor
from .study.worker import prime

Array = np.ndarray
#: default weight of each term; `parse_weights` starts from these
WEIGHTS: dict[str, float] = {
    "mse": 1.0,
    "time": 0.0,
    "distance": 0.0,
    "collision": 1.0,
    "failure": 1.0,
}
#: per-point means reported next to the fitness (metric columns, plus success as a rate)
SUMMARY = ("mse", "time", "distance", "success")


def parse_weights(text: str | Mapping[str, float] | None, *, source: str = "--weights") -> dict:
    """'mse=1,time=0.01' or a mapping -> all weights (the defaults for the terms not given)."""
    given: dict[str, Any] = {}
    if isinstance(text, str):
        for item in filter(None, (part.strip() for part in text.split(","))):
            key, sep, value = item.partition("=")
            if not sep:
                raise ConfigError(source, item, "expected TERM=WEIGHT, e.g. time=0.01")
            given[key.strip()] = value.strip()
    elif text is not None:
        given = dict(text)
    weights = dict(WEIGHTS)
    for key, value in given.items():
        if key not in WEIGHTS:
            terms = ", ".join(WEIGHTS)
            raise ConfigError(source, key, f"unknown term{did_you_mean(key, WEIGHTS)}; {terms}")
        try:
            weights[key] = float(value)
        except ValueError:
            raise ConfigError(source, key, f"weight must be a number, got {value!r}") from None
        if not weights[key] >= 0:
            raise ConfigError(source, key, f"weight must be >= 0, got {value!r}")
    return weights


Condition = dict[str, dict[str, Any]]  # role -> {name: value}


def conditions(vary: Mapping[str, Sequence[Any]] | None) -> list[Condition]:
    """Every combination of the varied values ('role.name' -> values), as role -> {name: value};
    one empty condition when nothing varies."""
    axes = [(key.partition("."), list(values)) for key, values in (vary or {}).items()]
    out = []
    for combo in itertools.product(*(values for _, values in axes)):
        condition: Condition = {}
        for ((role, _, name), _), value in zip(axes, combo, strict=True):
            condition.setdefault(role, {})[name] = value
        out.append(condition)
    return out


@dataclass(frozen=True)
class Space:
    """The search box: coordinate j sets parameter `keys[j]` = (role, name); `start` is the base."""

    keys: tuple[tuple[str, str], ...]
    specs: tuple[ParamSpec, ...]
    start: Array  # (D,) the base values, inside the box

    @property
    def lower(self) -> Array:
        return np.array([s.lo for s in self.specs], dtype=float)

    @property
    def upper(self) -> Array:
        return np.array([s.hi for s in self.specs], dtype=float)

    def values(self, point: Array) -> dict[str, dict[str, Any]]:
        """role -> {name: value} of one point (D,), integers rounded, as plain Python numbers."""
        out: dict[str, dict[str, Any]] = {}
        for (role, name), spec, v in zip(self.keys, self.specs, point.tolist(), strict=True):
            out.setdefault(role, {})[name] = round(v) if isinstance(spec.default, int) else v
        return out


@dataclass(frozen=True)
class Rollout:
    """One batched rollout of the objective: picklable, so any executor can run it."""

    index: int  # position among the rollouts of one evaluation
    scenario: Scenario
    plugins: dict[str, str]  # role -> plugin name
    params: dict[str, list[dict[str, Any]]]  # role -> one mapping per episode
    seeds: list[int]
    settings: LoopSettings


def run_rollout(task: Rollout) -> tuple[int, dict[str, Array]]:
    """Run one rollout: (its index, its metric columns, each (B,))."""
    metrics = rollout(task.scenario, task.plugins, task.params, task.seeds, task.settings).metrics
    return task.index, {k: np.asarray(v) for k, v in metrics.items()}


def _joined(parts: Sequence[dict[str, Array]], points: int) -> dict[str, Array]:
    """The metric columns of consecutive rollouts as one, each reshaped to (points, C S)."""
    return {k: np.concatenate([m[k] for m in parts]).reshape(points, -1) for k in parts[0]}


@dataclass(frozen=True)
class Evaluation:
    """Fitness (N,) of a batch of points and per-point means of `SUMMARY` metrics, each (N,)."""

    fitness: Array
    summary: dict[str, Array]


class Objective:
    """Scores (N, D) points of `space` by running every scenario x condition x seed (one
    rollout per scenario)."""

    def __init__(
        self,
        scenarios: Sequence[Scenario],
        plugins: Mapping[str, str],
        base: Mapping[str, Mapping[str, Any]],
        space: Space,
        *,
        seeds: Sequence[int] = (0,),
        conditions: Sequence[Condition] = ({},),
        weights: Mapping[str, float] | None = None,
        settings: LoopSettings | None = None,
        executor: Executor | None = None,
        cap: float | None = None,
    ) -> None:
        if not scenarios or not seeds or not conditions:
            raise ValueError("the objective needs at least one scenario, condition and seed")
        if cap is not None and not cap >= 1.0:
            raise ConfigError("--cap", str(cap), "expected a factor >= 1, e.g. 2, or none")
        self.scenarios, self.plugins, self.space = list(scenarios), dict(plugins), space
        self.base = {role: dict(base.get(role, {})) for role in plugins}
        self.conditions = list(conditions)
        self.seeds = [int(s) for s in seeds]
        self.weights = parse_weights(weights, source="weights")
        self.settings = settings or LoopSettings(record=False)
        self.executor = executor
        self.cap = cap
        # per scenario, the fastest time each case (condition x seed) reached the goal in
        self.fastest = np.full((len(self.scenarios), self.runs_per_point), np.inf)
        # per scenario, its longest episode in the last batch: the rollouts' expected lengths
        self.longest = np.array([sc.time_limit for sc in self.scenarios], dtype=float)
        self.primed = False  # whether this process ran the kernels before the executor's workers

    @property
    def runs_per_point(self) -> int:
        """Episodes per point and scenario: conditions x seeds."""
        return len(self.conditions) * len(self.seeds)

    def _params(self, points: Array) -> dict[str, list[dict[str, Any]]]:
        """Per role, B = N C S parameter mappings: base, condition, then the point's values."""
        per_point = [self.space.values(p) for p in points]
        out = {}
        for role, base in self.base.items():
            rows = [
                {**base, **condition.get(role, {}), **values.get(role, {})}
                for values in per_point
                for condition in self.conditions
            ]
            out[role] = [row for row in rows for _ in self.seeds]
        return out

    def rollouts(self, points: Array, workers: int = 1) -> list[Rollout]:
        """The rollouts that score `points` (N, D) on `workers`, longest first: per scenario,
        the points in ceil(workers / scenarios) consecutive groups, indexed scenario-major."""
        params, per = self._params(points), self.runs_per_point
        chunks = -(-workers // len(self.scenarios))
        seeds = self.seeds * (len(points) * len(self.conditions))
        groups = [g for g in np.array_split(np.arange(len(points)), chunks) if len(g)]
        tasks: list[Rollout] = []
        for scenario, settings in zip(self.scenarios, self.loop_settings(), strict=True):
            for group in groups:
                cut = slice(int(group[0]) * per, (int(group[-1]) + 1) * per)
                rows = {role: values[cut] for role, values in params.items()}
                tasks.append(
                    Rollout(len(tasks), scenario, self.plugins, rows, seeds[cut], settings)
                )
        return sorted(tasks, key=lambda task: -self.longest[task.index // len(groups)])

    def loop_settings(self) -> list[LoopSettings]:
        """Per scenario, the loop settings of its next rollout: capped at `cap` x the slowest
        case's fastest arrival once every case has arrived (see the module docstring)."""
        settings = []
        for fastest in self.fastest:
            slowest = float(fastest.max())
            if self.cap is None or not np.isfinite(slowest):
                settings.append(self.settings)
            else:
                settings.append(replace(self.settings, max_time=self.cap * slowest))
        return settings

    def episodes(self, points: Array) -> list[dict[str, Array]]:
        """Per scenario, the metrics of `points` (N, D), each reshaped to (N, C S); the
        rollouts run on the executor when there is one (the same numbers either way)."""
        pool = self.executor
        tasks = self.rollouts(points, 1 if pool is None else pool.workers)
        if pool is not None and not self.primed:  # kernels loaded once, before workers start
            self.primed = True
            first = tasks[0]
            prime(first.scenario, self.plugins, {r: rows[0] for r, rows in first.params.items()})
        done = dict(map(run_rollout, tasks) if pool is None else pool.run(run_rollout, tasks))
        per = len(tasks) // len(self.scenarios)
        ordered = [done[i] for i in range(len(tasks))]
        runs = [_joined(ordered[i : i + per], len(points)) for i in range(0, len(tasks), per)]
        for k, (fastest, m) in enumerate(zip(self.fastest, runs, strict=True)):
            arrived = np.where(m["success"].astype(bool), m["time"], np.inf)
            np.minimum(fastest, arrived.min(axis=0), out=fastest)
            self.longest[k] = m["time"].max()
        return runs

    def score(self, m: Mapping[str, Array]) -> Array:
        """Score of each episode, same shape as the metric arrays."""
        w = self.weights
        return (
            w["mse"] * m["mse"]
            + w["time"] * m["time"]
            + w["distance"] * m["distance"]
            + w["collision"] * m["collisions"]
            + w["failure"] * (1.0 - m["success"])
        )

    def evaluate(self, points: Array) -> Evaluation:
        """Fitness and summary of each point (N, D), averaged over scenarios x conditions x
        seeds."""
        runs = self.episodes(points)
        fitness = np.mean([self.score(m).mean(axis=1) for m in runs], axis=0)
        summary = {
            k: np.mean([m[k].astype(float).mean(axis=1) for m in runs], axis=0) for k in SUMMARY
        }
        return Evaluation(fitness, summary)

    def __call__(self, points: Array) -> Array:
        """Fitness (N,) of points (N, D): the signature `minimize` expects."""
        return self.evaluate(points).fitness
