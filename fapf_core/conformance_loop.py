"""The closed-loop part of the conformance check, for robots, planners and controllers.

The plugin under test runs with built-in partners (robot ``sim`` with IR noise, planner
``mapf``, controller ``pid``) in a batch of episodes that differ in seed and in parameters: the
first keeps the defaults, the others are drawn within the declared bounds (integers and
booleans too: studies batch trials that differ only in numbers).  That runs once with the
default text (Literal) parameters and once per other choice of each.  Every output of the
plugin's methods is checked as it comes (`conformance_outputs`); then the middle episode runs
alone, twice: it must give the same outputs both times, and the same as inside the batch.  A
plugin with kernels for the loop's compiled path (`compiled()`) runs the batch through
`run_episode` twice more, in the Python loop and in the compiled one: both must end every
episode alike, with the same metrics bit for bit.
"""

from __future__ import annotations

from typing import Any, Literal, get_args, get_origin

import numpy as np

from .conformance_outputs import Finding, check_call, outputs, show
from .episode import LoopSettings, run_episode
from .errors import ConfigError
from .interfaces import Context, Controller, Planner, Robot
from .params import Params, ParamSpec, build_params, describe
from .registry import get_registry
from .scenario import parse_scenario

BATCH, MIDDLE = 3, 1  # episodes per batch; the one also run alone (its neighbours differ)
SEEDS = [11, 12, 13]
STEPS, DT = 60, 0.05  # 3 s: the obstacle is in IR range from the start
IR_NOISE = 0.02  # m, the partner robot's: episodes with different seeds see different ranges
PARTNERS = {"robot": "sim", "planner": "mapf", "controller": "pid"}
SCENARIO = parse_scenario(
    {
        "name": "conformance",
        "description": "a short run past one obstacle",
        "bounds": [-2.0, -3.0, 8.0, 3.0],
        "time_limit": STEPS * DT,
        "start": {"pose": [0.0, 0.0, 0.0]},
        "goal": {"position": [6.0, 0.2]},
        "circles": [{"center": [2.5, 0.3], "radius": 0.4}],
    },
    "conformance scenario",
)
BASE_COMPILED = (Robot.compiled, Planner.compiled, Controller.compiled)  # None: no kernels
Record = list[dict[str, np.ndarray]]  # per step: "call output" -> array, batch axis first


def text_choices(model: type[Params]) -> dict[str, tuple[Any, ...]]:
    """The choices of each text (Literal) parameter."""
    fields = model.model_fields.items()
    return {n: get_args(f.annotation) for n, f in fields if get_origin(f.annotation) is Literal}


def variants(model: type[Params]) -> list[dict[str, Any]]:
    """The defaults, then one variant per other choice of each text parameter."""
    out: list[dict[str, Any]] = [{}]
    for name, choices in text_choices(model).items():
        default = model.model_fields[name].default
        out.extend({name: choice} for choice in choices if choice != default)
    return out


def draw(
    model: type[Params],
    fixed: dict[str, Any],
    rng: np.random.Generator,
    uniform: tuple[str, ...] = (),
) -> dict[str, Any]:
    """A parameter set within the declared bounds: numbers with both bounds drawn uniformly
    (integers as integers), booleans at random; the rest, and the `uniform` ones a batch must
    share, from `fixed` or the defaults."""
    error = None
    specs = [spec for spec in describe(model) if spec.name not in uniform]
    for _ in range(20):  # a model may refuse some combinations (checks across fields)
        drawn = {spec.name: _random(model, spec, rng) for spec in specs}
        values = {k: v for k, v in drawn.items() if v is not None} | fixed
        try:
            build_params(model, values, source=model.__name__)
            return values
        except ConfigError as exc:
            error = exc
    raise ConfigError(model.__name__, "", f"refuses parameters drawn within its bounds: {error}")


def _random(model: type[Params], spec: ParamSpec, rng: np.random.Generator) -> Any:
    """A random value of a boolean, or of a number within its bounds; None for the others."""
    annotation = model.model_fields[spec.name].annotation
    if annotation is bool:
        return bool(rng.integers(2))
    if spec.lo is None or spec.hi is None or annotation not in (int, float):
        return None
    if annotation is int:
        return int(rng.integers(np.ceil(spec.lo), np.floor(spec.hi) + 1))
    return float(rng.uniform(spec.lo, spec.hi))


class _Stop(Exception):
    """The run stops here with these findings."""

    def __init__(self, findings: list[Finding]) -> None:
        self.findings = findings


class Loop:
    """Runs the plugin under test (`kind`, `cls`) with the partners and checks its outputs."""

    def __init__(self, kind: str, cls: Any) -> None:
        reg = get_registry()
        self.kind = kind
        self.classes = {role: reg.get(role, name) for role, name in PARTNERS.items()}
        self.classes[kind] = cls

    def run(self, params: list[dict[str, Any]], seeds: list[int]) -> tuple[Record, list[Finding]]:
        """len(seeds) episodes, `params` the tested plugin's: every step's outputs and the
        findings; stops at the first step with any (broken outputs only upset the partners)."""
        record: Record = []
        try:
            robot, planner, controller, ctx = self.start(params, seeds)
            for step in range(STEPS):
                try:
                    self._step(robot, planner, controller, ctx, record)
                except _Stop as stop:
                    raise _Stop([f.at(step) for f in stop.findings]) from None
            self._call("robot", "close", robot.close)
        except _Stop as stop:
            return record, stop.findings
        return record, []

    def start(self, params: list[dict[str, Any]], seeds: list[int]) -> tuple[Any, ...]:
        """The three plugins, reset for the check scenario, and the robot's context."""
        b = self.batch = len(seeds)
        tested = self._call(self.kind, "__init__", self.classes[self.kind], params, seed=seeds)
        if self.kind == "robot":
            robot = tested
        else:
            wheel_speed = self.kind == "controller" and self._sends_wheel_speeds(params[0])
            values = {"ir_noise_std": IR_NOISE, "model": "kinematic" if wheel_speed else "dynamic"}
            robot = self._call("robot", "__init__", self.classes["robot"], [values] * b, seed=seeds)
        ctx = self._call("robot", "reset", robot.reset, SCENARIO, DT)
        self._check("robot", "reset", ctx, ctx)
        made = {self.kind: tested}
        for role, values in (("planner", {}), ("controller", {"output": ctx.spec.accepts})):
            if role not in made:
                made[role] = self._call(
                    role, "__init__", self.classes[role], [values] * b, seed=seeds
                )
            self._call(role, "reset", made[role].reset, ctx)
        return robot, made["planner"], made["controller"], ctx

    def _step(
        self, robot: Any, planner: Any, controller: Any, ctx: Context, record: Record
    ) -> None:
        """One control period: every output recorded, the tested plugin's checked."""
        row: dict[str, np.ndarray] = {}
        obs = self._call("robot", "sense", robot.sense)
        self._check("robot", "sense", obs, ctx, row)
        seen = outputs(obs)
        ref = self._call("planner", "plan", planner.plan, obs)
        self._check("planner", "plan", ref, ctx, row)
        self._unchanged("planner", "plan", seen, obs)
        planned = outputs(ref)
        cmd = self._call("controller", "control", controller.control, ref, obs)
        self._check("controller", "control", cmd, ctx, row)
        self._unchanged("controller", "control", seen, obs)
        self._unchanged("controller", "control", planned, ref)
        self._call("robot", "act", robot.act, cmd)
        self._check("robot", "truth", self._call("robot", "truth", robot.truth), ctx, row)
        if record and row.keys() != record[-1].keys():
            changed = sorted(name.partition(" ")[2] for name in row.keys() ^ record[-1].keys())
            what = "appear in some steps only: give the same extras every step"
            raise _Stop([Finding("plan()", ", ".join(changed), what)])
        record.append(row)

    def _check(
        self, role: str, method: str, value: Any, ctx: Context, row: dict | None = None
    ) -> None:
        """Check the outputs of one call if they are the tested plugin's; record them in `row`."""
        if role == self.kind:
            found = check_call(method, value, ctx, self.batch, DT)
            if found:
                raise _Stop(found)
        if row is not None:
            row.update({f"{method}() {name}": a for name, a in outputs(value).items()})

    def _unchanged(self, role: str, method: str, seen: dict[str, np.ndarray], value: Any) -> None:
        """The tested plugin must not write to its inputs (the next plugin reads them too)."""
        if role == self.kind:
            after = outputs(value)
            changed = [name for name, a in seen.items() if not identical(a, after.get(name, a[:0]))]
            if changed:
                what = "was modified: plugins must not write to their inputs"
                raise _Stop([Finding(f"{method}()", name, what) for name in changed])

    def _call(self, role: str, method: str, fn: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except Exception as exc:
            whose = "" if role == self.kind else f" of the partner {role} {PARTNERS[role]!r}"
            what = f"raised {type(exc).__name__}: {exc}"
            raise _Stop([Finding(f"{method}(){whose}", "", what)]) from exc

    def _sends_wheel_speeds(self, params: dict[str, Any]) -> bool:
        """Whether the tested controller sends wheel speeds (one step with the sim tells)."""
        try:
            robot = self.classes["robot"]([{}])
            ctx = robot.reset(SCENARIO, DT)
            planner, controller = self.classes["planner"]([{}]), self.classes["controller"](params)
            planner.reset(ctx)
            controller.reset(ctx)
            obs = robot.sense()
            return bool(controller.control(planner.plan(obs), obs).kind == "wheel_speed")
        except Exception:  # the run itself reports it
            return False


def closed_loop_problems(kind: str, cls: Any) -> list[str]:
    """What the closed-loop runs found wrong with a robot, planner or controller class."""
    loop, rng = Loop(kind, cls), np.random.default_rng(0)
    problems: list[str] = []
    for variant in variants(cls.Params):
        label = f"with {format_values(variant)}: " if variant else ""
        try:
            uniform = tuple(getattr(cls, "batch_uniform", ()))
            drawn = [draw(cls.Params, variant, rng, uniform) for _ in range(BATCH - 1)]
            params = [variant, *drawn]
        except ConfigError as exc:
            return [str(exc)]
        problems.extend(label + p for p in _run_problems(loop, params))
    return problems


def _run_problems(loop: Loop, params: list[dict[str, Any]]) -> list[str]:
    """Findings of the batch; else whether its middle episode alone is deterministic and
    gives the same outputs as in the batch."""
    record, found = loop.run(params, SEEDS)
    if found:
        return [_explain(f, params, SEEDS) for f in found]
    alone_params, alone_seeds = params[MIDDLE : MIDDLE + 1], SEEDS[MIDDLE : MIDDLE + 1]
    alone, found = loop.run(alone_params, alone_seeds)
    if found:
        return [f"run alone, {_explain(f, alone_params, alone_seeds)}" for f in found]
    episode = f"episode {MIDDLE} (seed {SEEDS[MIDDLE]}; {format_values(params[MIDDLE])})"
    again, _ = loop.run(alone_params, alone_seeds)
    diff = _first_difference(alone, 0, again, ("the first time", "the second"))
    if diff:
        return [
            f"not deterministic: {episode} run twice gives different outputs, first at {diff}; "
            "take random numbers only from generators seeded by self.seeds (fapf_core.noise), "
            "never from unseeded or global ones"
        ]
    diff = _first_difference(record, MIDDLE, alone, ("in the batch", "alone"))
    if diff:
        return [
            f"batch-dependent: {episode} gives other outputs in a batch of {BATCH} differing "
            f"episodes than alone, first at {diff}; an episode's outputs must depend only on its "
            "own parameters (self.p.x[b], not self.p.x[0]), seed and observations: no reductions "
            "across the batch, no generator shared by the batch (self.rng) for per-episode noise"
        ]
    return _compiled_problems(loop, params)


def _compiled_problems(loop: Loop, params: list[dict[str, Any]]) -> list[str]:
    """Whether the loop's compiled path gives the episodes the methods give, for a plugin with
    kernels for it."""
    if getattr(loop.classes[loop.kind], "compiled", None) in BASE_COMPILED:  # the defaults
        return []
    runs = []
    for record in (True, False):  # the Python loop records; the compiled one runs without
        settings = LoopSettings(dt=DT, record=record)
        try:
            robot, planner, controller, _ = loop.start(params, SEEDS)
            runs.append(run_episode(SCENARIO, robot, planner, controller, settings))
        except Exception as exc:
            where = "in the Python loop" if record else "in the compiled loop (compiled())"
            return [f"run_episode {where} raised {type(exc).__name__}: {exc}"]
    methods, kernels = (run.metrics for run in runs)
    for name, value in methods.items():
        a, b = np.asarray(value), np.asarray(kernels[name])
        if not identical(a, b):
            e = next(i for i in range(len(a)) if not identical(a[i : i + 1], b[i : i + 1]))
            return [
                f"compiled() disagrees with the methods: metric {name!r} of episode {e} is "
                f"{show(a[e])} through them and {show(b[e])} in the compiled loop; the kernels "
                "compiled() returns must compute what sense/plan/control/act do"
            ]
    return []


def _first_difference(a: Record, index: int, b: Record, names: tuple[str, str]) -> str | None:
    """Where episode `index` of run `a` first differs from the one episode of run `b`."""
    for step, (row_a, row_b) in enumerate(zip(a, b, strict=False)):
        for name, value in row_a.items():
            x, y = value[index], row_b.get(name)
            if y is None or not identical(x, y[0]):
                shown = "nothing" if y is None else show(y[0])
                gap = "" if y is None else _gap(x, y[0])
                return f"step {step}, {name}: {show(x)} {names[0]}, {shown} {names[1]}{gap}"
    if len(a) != len(b):
        return f"the end: {len(a)} steps {names[0]}, {len(b)} {names[1]}"
    return None


def identical(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit for bit the same (a study's table must not depend on its batching)."""
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def _gap(a: np.ndarray, b: np.ndarray) -> str:
    if a.shape != b.shape or a.dtype.kind != "f" or b.dtype.kind != "f":
        return ""
    return f" (apart by up to {np.nanmax(np.abs(a - b)):.2g})"


def _explain(f: Finding, params: list[dict[str, Any]], seeds: list[int]) -> str:
    """A finding in words: the call, the output, what is wrong, and for which episode."""
    text = " ".join(part for part in (f.call, f.output, f.what) if part)
    step = "" if f.step is None else f"step {f.step}, "
    if f.episode is not None:
        values = format_values(params[f.episode]) or "default parameters"
        where = f"episode {f.episode} of {len(seeds)}: seed {seeds[f.episode]}, {values}"
        return f"{text} ({step}{where})"
    episodes = "; ".join(f"[{format_values(p) or 'defaults'}]" for p in params)
    batch = f"a batch of {len(seeds)} episodes with seeds {seeds}" if len(seeds) > 1 else "alone"
    return f"{text} ({step}{batch}, parameters {episodes})"


def format_values(values: dict[str, Any]) -> str:
    """Parameter values as a message shows them: name=value, numbers to 6 digits."""
    return ", ".join(
        f"{k}={show(v) if isinstance(v, float) else repr(v)}" for k, v in values.items()
    )
