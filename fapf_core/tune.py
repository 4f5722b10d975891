"""Tune plugins' declared tunable parameters with an ask/tell optimiser (`fapf tune`).

`tune()` searches the box given by the parameters' declared bounds (`fapf_core.params`),
scoring each batch of points with `fapf_core.objective.Objective` (one batched rollout per
scenario).  The base point (the plugins' defaults overlaid with the given fixed values) replaces
the first point of the first batch, so the result is never worse than the start and the
provenance records the objective before and after.  Ctrl-C (KeyboardInterrupt) stops the search
and keeps the best point found so far (reason 'interrupted'); the parameter file is still
written.

The parameter file (`write_params`) holds ``[planner]`` and ``[controller]`` tables as
`fapf_core.build.load_params_file` reads them (``name`` and ``params``: the fixed values plus the
tuned ones) and a ``[provenance]`` table.  The robot is a condition of the tuning, not a result:
its name and parameters (e.g. the IR noise) go to the provenance only, so a study's own robot
settings are not overridden by a tuned file.
"""

from __future__ import annotations

import datetime as dt
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
from tqdm import tqdm

from .build import ROLES
from .episode import LoopSettings
from .errors import ConfigError, did_you_mean
from .interfaces import Optimizer, OptimizeResult
from .objective import Condition, Objective, Space, conditions, parse_weights
from .params import ParamSpec, build_params, tunable_specs
from .registry import get_registry
from .scenario import Scenario
from .study.executor import Executor
from .study.sources import load_scenarios

Array = np.ndarray
DEFAULT_PLUGINS = {"robot": "sim", "planner": "mapf", "controller": "pid"}
#: roles tuned when no names are given (robot parameters are physical: only on request)
DEFAULT_ROLES = ("planner", "controller")
WRITTEN_ROLES = ("planner", "controller")


@dataclass
class TuneResult:
    """What `tune` found: plugins, the parameters to write, the optimum and its provenance."""

    plugins: dict[str, str]  # role -> plugin name
    params: dict[str, dict[str, Any]]  # role -> fixed values overlaid with the tuned ones
    tuned: dict[str, dict[str, Any]]  # role -> the tuned values alone
    start: dict[str, dict[str, Any]]  # role -> the same parameters at the base point
    optimum: OptimizeResult  # x, fun, evaluations, iterations, reason, history (best, mean)
    baseline: dict[str, float]  # fitness and metric means at the base point
    best: dict[str, float]  # the same at the best point
    provenance: dict[str, Any] = field(default_factory=dict)

    def to_toml(self) -> dict[str, Any]:
        """The parameter file as a TOML document (dict)."""
        doc: dict[str, Any] = {
            role: {"name": self.plugins[role], "params": self.params.get(role, {})}
            for role in WRITTEN_ROLES
        }
        doc["provenance"] = self.provenance
        return doc


def resolve_plugins(plugins: Mapping[str, str | None]) -> dict[str, str]:
    """role -> plugin name, with `fapf run`'s defaults for the roles not given; names checked."""
    unknown = set(plugins) - set(ROLES)
    if unknown:
        role = sorted(unknown)[0]
        raise ConfigError("plugins", role, f"unknown role{did_you_mean(role, ROLES)}")
    out = {role: plugins.get(role) or DEFAULT_PLUGINS[role] for role in ROLES}
    for role, name in out.items():
        get_registry().get(role, name)  # raises PluginError naming what is installed
    return out


def search_space(
    plugins: Mapping[str, str],
    base: Mapping[str, Mapping[str, Any]],
    names: Sequence[str] | None = None,
) -> Space:
    """The box of the parameters to tune: 'role.name' items, or 'role' for all of its tunables.

    Without names: every tunable parameter of the planner and the controller.
    """
    chosen: list[tuple[str, ParamSpec]] = []
    for item in names or DEFAULT_ROLES:
        role, _, name = item.strip().partition(".")
        if role not in ROLES:
            known = f"{did_you_mean(role, ROLES)}; roles: {', '.join(ROLES)}"
            raise ConfigError("--tune", item, f"unknown role {role!r}{known}")
        model = get_registry().get(role, plugins[role]).Params
        try:
            specs = tunable_specs(model, [name] if name else None)
        except ConfigError as exc:
            raise ConfigError("--tune", item, f"{role} {plugins[role]!r}: {exc.reason}") from None
        if not specs:
            raise ConfigError("--tune", item, f"{role} {plugins[role]!r} has no tunable parameter")
        chosen += [(role, s) for s in specs]
    keys = tuple((role, s.name) for role, s in chosen)
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise ConfigError("--tune", ".".join(dup), "named twice")
    start = [base.get(role, {}).get(s.name, s.default) for role, s in chosen]
    return Space(keys, tuple(s for _, s in chosen), np.asarray(start, dtype=float))


def check_base(plugins: Mapping[str, str], base: Mapping[str, Mapping[str, Any]]) -> None:
    """Refuse unknown or out-of-range fixed values before any episode runs."""
    for role, values in base.items():
        model = get_registry().get(role, plugins[role]).Params
        build_params(model, values, source=f"{role} {plugins[role]!r}")


def check_vary(
    plugins: Mapping[str, str],
    base: Mapping[str, Mapping[str, Any]],
    space: Space,
    vary: Mapping[str, Any] | None,
) -> list[Condition]:
    """The conditions of `vary` ('role.name' -> non-empty list of values), each checked with
    the base values like a fixed value; a parameter cannot be both tuned and varied."""
    tuned = {f"{role}.{name}" for role, name in space.keys}
    for key, values in (vary or {}).items():
        role, dot, name = key.partition(".")
        if not dot or role not in ROLES:
            raise ConfigError("--vary", key, "expected ROLE.NAME, e.g. robot.payload_mass")
        if not isinstance(values, (list, tuple)) or not values:
            expected = f"expected a non-empty list of values, e.g. [0.0, 50.0], got {values!r}"
            raise ConfigError("--vary", key, expected)
        if key in tuned:
            raise ConfigError("--vary", key, "is also tuned: a parameter is tuned or varied")
        for value in values:
            try:
                check_base(plugins, {role: {**base[role], name: value}})
            except ConfigError as exc:
                raise ConfigError("--vary", key, str(exc)) from None
    return conditions(vary)


def make_optimizer(
    name: str, space: Space, settings: Mapping[str, Any] | None, seed: int
) -> Optimizer:
    """Instantiate optimiser plugin `name` over the space's box."""
    cls = get_registry().get("optimizer", name)
    optimizer: Optimizer = cls(space.lower, space.upper, dict(settings or {}), seed=seed)
    return optimizer


class _Tracker:
    """Best point, its summary, the baseline and the (best, mean) history, as batches arrive."""

    def __init__(self) -> None:
        self.x: Array | None = None
        self.best: dict[str, float] = {"fitness": np.inf}
        self.baseline: dict[str, float] = {}
        self.history: list[tuple[float, float]] = []

    def add(self, x: Array, fitness: Array, summary: Mapping[str, Array]) -> None:
        """Take one scored batch: x (N, D), fitness (N,), summary metric -> (N,)."""

        def row(i: int) -> dict[str, float]:
            return {"fitness": float(fitness[i]), **{k: float(v[i]) for k, v in summary.items()}}

        if not self.baseline:
            self.baseline = row(0)
        i = int(np.argmin(np.nan_to_num(fitness, nan=np.inf)))
        if fitness[i] < self.best["fitness"]:
            self.x, self.best = x[i].copy(), row(i)
        self.history.append((self.best["fitness"], float(np.mean(fitness))))


def tune(
    scenarios: Sequence[str | Scenario],
    plugins: Mapping[str, str | None],
    *,
    executor: Executor | None = None,
    out: str | Path | None = None,
    progress: bool | str = False,
    command: str = "",
    **options: Any,
) -> TuneResult:
    """Check the tuning (`prepare`, which takes `options`) and run it (`Tuning.run`)."""
    job = prepare(scenarios, plugins, **options)
    return job.run(executor=executor, out=out, progress=progress, command=command)


@dataclass
class Tuning:
    """A checked tuning, ready to run: `prepare` refuses bad arguments before anything starts
    (so that a command can open its executor only for a valid tuning)."""

    plugins: dict[str, str]
    base: dict[str, dict[str, Any]]
    optimizer: Optimizer
    objective: Objective
    seed: int
    vary: Mapping[str, Sequence[Any]] | None

    def run(
        self,
        *,
        executor: Executor | None = None,
        out: str | Path | None = None,
        progress: bool | str = False,
        command: str = "",
    ) -> TuneResult:
        """Search, with the rollouts on `executor` when given (split as the objective says;
        the caller opens and closes it), else in this process.  `progress` shows a bar, labelled
        'tune' or with the string given.  Writes the parameter file to `out` when given (also
        after Ctrl-C).  Raises KeyboardInterrupt only when interrupted before the first batch
        was scored."""
        opt, objective = self.optimizer, self.objective
        base, space = self.base, objective.space
        objective.executor = executor
        started = time.perf_counter()
        tracker, reason = _search(opt, objective, progress)
        elapsed = time.perf_counter() - started
        assert tracker.x is not None  # _search re-raises a Ctrl-C that came before any score
        optimum = replace(
            opt.result(), x=tracker.x, fun=tracker.best["fitness"], history=tracker.history
        )
        optimum = replace(optimum, reason=reason or optimum.reason)
        tuned = space.values(tracker.x)
        result = TuneResult(
            plugins=self.plugins,
            params={role: {**base[role], **tuned.get(role, {})} for role in WRITTEN_ROLES},
            tuned=tuned,
            start=space.values(space.start),
            optimum=optimum,
            baseline=tracker.baseline,
            best=tracker.best,
        )
        result.provenance = _provenance(
            result, objective, opt, seed=self.seed, vary=self.vary, elapsed=elapsed, command=command
        )
        if out is not None:
            write_params(result, out)
        return result


def prepare(
    scenarios: Sequence[str | Scenario],
    plugins: Mapping[str, str | None],
    *,
    params: Mapping[str, Mapping[str, Any]] | None = None,
    names: Sequence[str] | None = None,
    seeds: Sequence[int] = (0,),
    vary: Mapping[str, Sequence[Any]] | None = None,
    optimizer: str = "pso",
    settings: Mapping[str, Any] | None = None,
    iterations: int | None = None,
    seed: int = 0,
    weights: Mapping[str, float] | None = None,
    loop: LoopSettings | None = None,
    cap: float | None = None,
) -> Tuning:
    """Check a tuning of `names` ('role.param' or 'role'; default: planner and controller) of
    `plugins` and build its optimiser and objective.

    `params` are fixed values per role (e.g. ``{"robot": {"ir_noise_std": 0.02}}``); `vary`
    gives fixed parameters several values ('role.name' -> list), and the fitness is the mean over
    every combination (e.g. ``{"robot.payload_mass": [0.0, 50.0]}``); `settings` configure the
    optimiser (`iterations`, when given, overrides its budget); `seed` seeds it.  `cap` turns on
    adaptive capping (fapf_core.objective): episodes stop at `cap` times the fastest arrival so
    far.  Bad arguments raise ConfigError here, before anything runs.
    """
    plugins = resolve_plugins(plugins)
    base = {role: dict((params or {}).get(role, {})) for role in ROLES}
    check_base(plugins, base)
    space = search_space(plugins, base, names)
    varied = check_vary(plugins, base, space, vary)
    settings = {**(settings or {}), **({"iterations": iterations} if iterations else {})}
    opt = make_optimizer(optimizer, space, settings, seed)
    loaded = [
        s for sc in scenarios for s in ([sc] if isinstance(sc, Scenario) else load_scenarios(sc))
    ]
    objective = Objective(
        loaded,
        plugins,
        base,
        space,
        seeds=seeds,
        conditions=varied,
        weights=parse_weights(weights),
        settings=loop,
        cap=cap,
    )
    return Tuning(plugins, base, opt, objective, seed, vary)


def _search(
    opt: Optimizer, objective: Objective, progress: bool | str
) -> tuple[_Tracker, str | None]:
    """Ask/tell until the optimiser stops or Ctrl-C; the first point asked is the base point."""
    tracker = _Tracker()
    total = getattr(opt.params, "iterations", None)
    label = progress if isinstance(progress, str) else "tune"
    bar = tqdm(total=total, desc=label, unit="it", disable=not progress, dynamic_ncols=True)
    try:
        while opt.stop_reason is None:
            x = opt.ask()
            if not tracker.history:
                x[0] = objective.space.start  # in place: the optimiser keeps the points told
            scored = objective.evaluate(x)
            opt.tell(x, scored.fitness)
            tracker.add(x, scored.fitness, scored.summary)
            bar.update(1)
            bar.set_postfix(best=f"{tracker.best['fitness']:.5g}", refresh=False)
    except KeyboardInterrupt:
        if objective.executor is not None:
            objective.executor.cancel()
        if tracker.x is None:
            raise
        return tracker, "interrupted"
    finally:
        bar.close()
    return tracker, None


def _provenance(
    result: TuneResult,
    objective: Objective,
    opt: Optimizer,
    *,
    seed: int,
    vary: Mapping[str, Sequence[Any]] | None,
    elapsed: float,
    command: str,
) -> dict[str, Any]:
    """Everything needed to judge and repeat the run, as plain TOML values."""
    from . import __version__

    o = result.optimum
    return {
        "fapf_version": __version__,
        "date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "command": command,
        "scenarios": [sc.name for sc in objective.scenarios],
        "seeds": objective.seeds,
        "vary": {key: list(values) for key, values in (vary or {}).items()},
        "tuned": [f"{role}.{name}" for role, name in objective.space.keys],
        "robot": {"name": result.plugins["robot"], "params": objective.base["robot"]},
        "objective": {
            "fitness": "mean over scenarios x conditions (vary) x seeds of w_mse mse + w_time "
            "time + w_distance distance + w_collision collisions + w_failure (1 - success)",
            "weights": objective.weights,
            "loop": asdict(objective.settings),
            "cap": objective.cap,  # adaptive capping factor; absent when off
        },
        "optimizer": {"name": opt.name, "seed": seed, "settings": opt.params.model_dump()},
        "budget": {
            "iterations": o.iterations,
            "evaluations": o.evaluations,
            "episodes": o.evaluations * objective.runs_per_point * len(objective.scenarios),
            "elapsed_s": round(elapsed, 1),
            "reason": o.reason,
            "executor": _executor(objective.executor),
        },
        "baseline": result.baseline,
        "best": result.best,
        "history": {"best": [b for b, _ in o.history], "mean": [m for _, m in o.history]},
    }


def _executor(executor: Executor | None) -> dict[str, Any]:
    """Where the rollouts ran (it explains the elapsed time)."""
    if executor is None:
        return {"name": "inprocess", "workers": 1}
    return {"name": executor.name, "workers": executor.workers}


def write_params(result: TuneResult, path: str | Path) -> Path:
    """Write the parameter file (loadable by `fapf run --params` and study files)."""
    path = Path(path)
    path.write_text(tomli_w.dumps(_plain(result.to_toml())))
    return path


def _plain(value: Any) -> Any:
    """numpy scalars and tuples -> Python values TOML can hold (None entries are dropped)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items() if v is not None}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value
