"""Public conformance check: does a plugin class keep its interface and fapf's promises?

Used by the test suite on every registered plugin, by ``fapf check`` and by plugin authors:
``check_plugin("planner", MyPlanner)`` raises ConformanceError listing every problem, each
naming the method, the output, the episode and its parameters.  Checked, by kind:

- every kind: the declaration (name, one-line summary, a `Params` model whose defaults
  validate, every parameter described, tunable ones bounded);
- robot, planner, controller: closed-loop runs of differing episodes, every output checked,
  determinism and batch independence (`fapf_core.conformance_loop`), for each choice of each
  text parameter (a robot that `requires_hardware` is checked on its declaration only);
- optimizer: ask/tell on a box: points inside it, a result that is the best point told, the
  counts, the same points for the same seed;
- executor: every task's result once, repeated runs, a task's exception reaching the caller;
- scenario_source: an unknown reference refused with ConfigError; with `spec` (a reference
  it can resolve, e.g. "0-2" for barn), well-formed, deterministic scenarios.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .conformance_loop import closed_loop_problems, format_values, variants
from .conformance_outputs import show
from .errors import ConfigError, FapfError, PluginError, did_you_mean
from .interfaces import OptimizeResult
from .params import Params, build_params, describe
from .registry import BASES, PluginInfo, get_registry
from .scenario import Scenario
from .world import World

LOWER, UPPER = np.array([-1.0, 0.0, 10.0]), np.array([1.0, 5.0, 1000.0])  # optimiser box
ROUNDS = 25  # ask/tell rounds at most
NO_SUCH = "conformance-check-no-such-reference"


class ConformanceError(FapfError, AssertionError):
    """A plugin breaks its interface; the message lists each problem (also in `problems`)."""

    def __init__(self, plugin: str, problems: list[str]) -> None:
        self.problems = problems
        super().__init__(f"{plugin}: " + "; ".join(problems))


def check_plugin(kind: str, cls: Any, *, spec: str | None = None) -> None:
    """Raise ConformanceError unless `cls` is a well-formed, deterministic, batch-safe plugin
    of `kind` (`spec`: a reference a scenario source resolves, to check its scenarios)."""
    problems = plugin_problems(kind, cls, spec=spec)
    if problems:
        raise ConformanceError(f"{kind} {getattr(cls, 'name', cls)!r}", problems)


def plugin_problems(kind: str, cls: Any, *, spec: str | None = None) -> list[str]:
    """Every problem the check finds with `cls` as a plugin of `kind`; [] when it conforms."""
    if kind not in BASES:
        raise PluginError(f"unknown plugin kind {kind!r}{did_you_mean(kind, BASES)}")
    problems = _declaration_problems(kind, cls)
    if problems:
        return problems
    if kind in ("robot", "planner", "controller"):
        return [] if getattr(cls, "requires_hardware", False) else closed_loop_problems(kind, cls)
    if kind == "optimizer":
        return _optimizer_problems(cls)
    if kind == "executor":
        return _executor_problems(cls)
    return _source_problems(cls, spec)


def _declaration_problems(kind: str, cls: Any) -> list[str]:
    if not isinstance(cls, type) or not issubclass(cls, BASES[kind]):
        return [f"not a subclass of fapf_core {BASES[kind].__name__}"]
    problems = []
    name, summary = getattr(cls, "name", ""), getattr(cls, "summary", "")
    if not isinstance(name, str) or not name.isidentifier():
        problems.append(f"name {name!r} must be an identifier-like string")
    if not isinstance(summary, str) or not summary or "\n" in summary:
        problems.append("summary must be one non-empty line")
    model = getattr(cls, "Params", None)
    if not isinstance(model, type) or not issubclass(model, Params):
        return [*problems, "Params must be a subclass of fapf_core.Params"]
    try:
        model()
    except Exception as exc:
        return [*problems, f"Params() with defaults fails: {exc}"]
    for p in describe(model):
        if not p.description:
            problems.append(f"parameter {p.name!r} has no description")
        if p.tunable and (p.lo is None or p.hi is None):
            problems.append(f"tunable parameter {p.name!r} needs bounds")
    return problems


def _bowl(x: np.ndarray) -> np.ndarray:
    """A quadratic bowl over the box, lowest off its centre: (N, D) points -> (N,) fitness."""
    span = UPPER - LOWER
    return (((x - LOWER) / span - 0.3) ** 2).sum(axis=1)


def _optimizer_problems(cls: Any) -> list[str]:
    problems: list[str] = []
    for variant in variants(cls.Params):
        label = f"with {format_values(variant)}: " if variant else ""
        asked, found = _optimize(cls, variant)
        if not found:
            again, _ = _optimize(cls, variant)
            same = len(asked) == len(again) and all(map(np.array_equal, asked, again))
            if not same:
                found = ["not deterministic: the same seed asks for different points"]
        problems.extend(label + p for p in found)
    return problems


def _optimize(cls: Any, params: dict[str, Any]) -> tuple[list[np.ndarray], list[str]]:
    """Up to ROUNDS ask/tell rounds on the bowl: the points asked and the problems found."""
    asked: list[np.ndarray] = []
    best = np.inf
    call = "the constructor"
    try:
        optimizer = cls(LOWER, UPPER, params, seed=7)
        for _ in range(ROUNDS):
            call = "stop_reason"
            reason = optimizer.stop_reason
            if reason is not None:
                if not isinstance(reason, str):
                    return asked, [f"stop_reason must be None or a str, got {reason!r}"]
                break
            call = "ask()"
            x = optimizer.ask()
            problem = _points_problem(x)
            if problem:
                return asked, [f"ask() {problem} (round {len(asked)})"]
            asked.append(x.copy())
            fitness = _bowl(x)
            best = min(best, float(fitness.min()))
            call = "tell()"
            optimizer.tell(x, fitness)
        call = "result()"
        result = optimizer.result()
    except Exception as exc:
        return asked, [f"{call} raised {type(exc).__name__}: {exc} (round {len(asked)})"]
    return asked, _result_problems(result, asked, best)


def _points_problem(x: Any) -> str | None:
    """What is wrong with the points an ask() returned, or None."""
    d = len(LOWER)
    if not isinstance(x, np.ndarray) or x.ndim != 2 or x.shape[1] != d or not len(x):
        return f"must return an (N, {d}) numpy array of points, got {show(x)}"
    if x.dtype.kind != "f" or not np.all(np.isfinite(x)):
        return f"must return finite float points, got dtype {x.dtype}: {show(x)}"
    outside = ((x < LOWER) | (x > UPPER)).any(axis=1)
    if outside.any():
        i = int(np.argmax(outside))
        return f"returned point {i} = {show(x[i])} outside [lower, upper] = {LOWER}, {UPPER}"
    return None


def _result_problems(result: Any, asked: list[np.ndarray], best: float) -> list[str]:
    if not isinstance(result, OptimizeResult):
        return [f"result() must return a fapf_core.OptimizeResult, got {result!r:.80}"]
    x = np.asarray(result.x, dtype=float)
    if x.ndim != 1 or _points_problem(x[None]):
        return [f"result().x = {show(x)} must be one point ({len(LOWER)},) inside the box"]
    problems = []
    if result.fun != best:
        problems.append(f"result().fun = {result.fun}, but the best fitness told was {best}")
    at_x = float(_bowl(x[None])[0])
    if not np.isclose(at_x, result.fun, rtol=1e-12, atol=0.0):
        problems.append(f"result().x has fitness {at_x}, not result().fun = {result.fun}")
    counts = (result.evaluations, result.iterations)
    told = (sum(len(x) for x in asked), len(asked))
    if counts != told:
        problems.append(
            f"result() counts {counts[0]} evaluations in {counts[1]} iterations; "
            f"{told[0]} points were told in {told[1]} tell() calls"
        )
    return problems


class _TaskFailed(Exception):
    """What the executor check's failing task raises; the executor must hand it on."""


def _square(x: int) -> int:
    """The executor check's task (module level, so that worker processes can import it)."""
    return x * x


def _fail_on_three(x: int) -> int:
    """A task that fails for x == 3."""
    if x == 3:
        raise _TaskFailed("task 3 fails on purpose")
    return x


def _executor_problems(cls: Any) -> list[str]:
    values = {"workers": 2} if "workers" in cls.Params.model_fields else {}
    problems = []
    try:
        with cls(build_params(cls.Params, values, source=cls.name)) as executor:
            for tasks in ([0, 1, 2, 3, 4, 5], [6, 7], []):
                got = sorted(executor.run(_square, tasks))
                if got != [_square(t) for t in tasks]:
                    problems.append(
                        f"run(fn, {tasks}) gave {got}: expected fn(task) once for each task "
                        "(in any order), on every run of the same executor"
                    )
            try:
                list(executor.run(_fail_on_three, [1, 2, 3, 4]))
                problems.append("run() swallowed the exception of a failing task")
            except _TaskFailed:
                pass
    except Exception as exc:
        problems.append(f"raised {type(exc).__name__}: {exc}")
    return problems


def _source_problems(cls: Any, spec: str | None) -> list[str]:
    source = cls(cls.Params(), Path.cwd())
    problems = []
    try:
        problems += _scenarios_problems(source.scenarios(NO_SUCH), NO_SUCH)
    except ConfigError:
        pass
    except Exception as exc:
        problems.append(
            f"scenarios({NO_SUCH!r}) raised {type(exc).__name__}: {exc}; a reference the source "
            "cannot resolve must raise fapf_core.ConfigError saying what is wrong"
        )
    if spec is None:
        return problems
    try:
        first, second = source.scenarios(spec), source.scenarios(spec)
    except Exception as exc:
        return [*problems, f"scenarios({spec!r}) raised {type(exc).__name__}: {exc}"]
    problems += _scenarios_problems(first, spec)
    if not problems and [s.model_dump() for _, s in first] != [s.model_dump() for _, s in second]:
        problems.append(f"not deterministic: scenarios({spec!r}) gave other scenarios the 2nd time")
    return problems


def _scenarios_problems(found: Any, spec: str) -> list[str]:
    """What is wrong with what scenarios(spec) returned."""
    call = f"scenarios({spec!r})"
    pairs = isinstance(found, list) and all(
        isinstance(p, tuple)
        and len(p) == 2
        and isinstance(p[0], str)
        and isinstance(p[1], Scenario)
        for p in found
    )
    if not pairs:
        return [f"{call} must return a list of (label, Scenario) pairs, got {found!r:.80}"]
    if not found:
        return [f"{call} gave no scenarios: refuse a reference it cannot resolve (ConfigError)"]
    labels = [label for label, _ in found]
    problems = [
        f"{call} gives label {x!r} twice" for x in sorted(set(labels)) if labels.count(x) > 1
    ]
    for label, sc in found:
        x0, y0, x1, y1 = sc.bounds
        start, goal = np.array(sc.start.pose[:2]), np.array(sc.goal.position)
        for what, point in (("start", start), ("goal", goal)):
            if not (x0 <= point[0] <= x1 and y0 <= point[1] <= y1):
                problems.append(f"{call}: {label} has its {what} {show(point)} outside its bounds")
        no_rays = np.zeros((1, 0))
        if World.from_scenario(sc).scan(start[None], no_rays, no_rays, 0.0)[1][0] <= 0:
            problems.append(f"{call}: {label} starts inside an obstacle at {show(start)}")
    return problems


def select_plugins(text: str) -> tuple[list[PluginInfo], str | None]:
    """The plugins `fapf check TEXT` means and, for `SOURCE:SPEC`, the spec: a distribution's
    (first: `fapf` is the built-ins), `KIND.NAME`, a name only one plugin has, or a scenario
    source with a reference to resolve (`barn:0-2`)."""
    infos = get_registry().all()
    mine = [i for i in infos if i.distribution == text]
    if mine:
        return mine, None
    name, colon, spec = text.partition(":")
    kind, dot, bare = name.rpartition(".")
    found = [
        i
        for i in infos
        if i.name == bare and (not dot or i.kind == kind)
        if not colon or i.kind == "scenario_source"
    ]
    if len(found) == 1:
        return found, spec if colon else None
    if found:
        names = ", ".join(f"{i.kind}.{i.name}" for i in found)
        raise PluginError(f"{text!r} names {len(found)} plugins ({names}); give one as KIND.NAME")
    choices = {i.distribution for i in infos} | {f"{i.kind}.{i.name}" for i in infos}
    choices |= {i.name for i in infos}
    dists = ", ".join(sorted({i.distribution for i in infos}))
    raise PluginError(
        f"no distribution or plugin {text!r}{did_you_mean(text, choices)}; distributions: "
        f"{dists}; plugins as KIND.NAME: see `fapf plugins --brief`"
    )
