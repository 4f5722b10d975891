"""What each output of a robot, planner or controller must be, as the conformance loop checks it.

One check per call (reset, sense, plan, control, truth): type, shape (batch axis first), dtype,
finite values, headings wrapped to (-pi, pi] and the robot's limits.  Each finding names the
call, the output, what is wrong and, where it is one episode's value, the episode.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Any, get_args

import numpy as np

from .interfaces import Command, CommandKind, Context, Observation, Reference, RobotSpec, Truth

TOLERANCE = 1e-9  # relative slack on the limits, for rounding in the plugin's own arithmetic
DTYPES = {"float": "a float array", "bool": "a bool array", "number": "a numeric or bool array"}


@dataclass(frozen=True)
class Finding:
    """One problem with one output: `call` returned `output`, which `what`."""

    call: str  # e.g. "plan()"
    output: str  # e.g. "Reference.v"; "" for the call as a whole
    what: str  # e.g. "= 50 exceeds ctx.spec.v_max = 0.5"
    episode: int | None = None  # the first episode concerned, when it is one episode's value
    step: int | None = None  # control period, counted from 0; None before the first

    def at(self, step: int) -> Finding:
        return replace(self, step=step)


class _Checks:
    """Collects the findings on the outputs of one call."""

    def __init__(self, method: str, batch: int) -> None:
        self.call, self.batch = f"{method}()", batch
        self.found: list[Finding] = []

    def fail(self, name: str, what: str, episode: int | None = None) -> bool:
        self.found.append(Finding(self.call, name, what, episode))
        return False

    def type(self, value: Any, expected: type) -> bool:
        if isinstance(value, expected):
            return True
        return self.fail("", f"must return a fapf_core.{expected.__name__}, got {value!r:.80}")

    def array(self, name: str, value: Any, shape: tuple[int | None, ...], dtype: str) -> bool:
        """An ndarray of `shape` (None: any length) and `dtype`; finite when float."""
        if not isinstance(value, np.ndarray):
            return self.fail(name, f"must be a numpy array, got {type(value).__name__}")
        wanted = str(tuple("K" if n is None else n for n in shape)).replace("'", "")
        fits = len(value.shape) == len(shape)
        if not fits or any(n not in (None, m) for n, m in zip(shape, value.shape, strict=True)):
            return self.fail(name, f"has shape {value.shape}, expected {wanted} (B = {self.batch})")
        kind = value.dtype.kind
        ok = {"float": kind == "f", "bool": kind == "b", "number": kind in "biuf"}[dtype]
        if not ok:
            return self.fail(name, f"has dtype {value.dtype}, expected {DTYPES[dtype]}")
        return dtype != "float" or self.where(name, value, ~np.isfinite(value), "is not finite")

    def where(self, name: str, value: np.ndarray, bad: np.ndarray, what: str | Callable) -> bool:
        """Fail for the first episode (row) where `bad` holds; `what` may take the episode."""
        rows = bad.reshape(len(bad), -1).any(axis=1)
        if not rows.any():
            return True
        b = int(np.argmax(rows))
        text = what(b) if callable(what) else what
        return self.fail(name, f"= {show(value[b])} {text}", b)

    def wrapped(self, name: str, angles: np.ndarray) -> None:
        outside = np.abs(angles) > np.pi
        self.where(name, angles, outside, "is not wrapped to (-pi, pi] (fapf_core.mathutil.wrap)")


def show(value: Any) -> str:
    """A value as a message shows it: numbers to 6 significant digits."""
    value = np.asarray(value)
    if value.ndim == 0:
        return f"{value.item():.6g}" if value.dtype.kind == "f" else str(value.item())
    number = {"float_kind": lambda v: f"{v:.6g}"}
    return np.array2string(value, separator=", ", threshold=8, formatter=number)  # type: ignore[arg-type]


def _context(c: _Checks, ctx: Any, _: Any, dt: float) -> None:
    if not c.type(ctx, Context):
        return
    b = c.batch
    if ctx.batch != b or ctx.dt != dt:
        c.fail("Context", f"has batch {ctx.batch} and dt {ctx.dt}; reset() was given {b}, {dt}")
    spec = ctx.spec
    if not isinstance(spec, RobotSpec):
        c.fail("Context.spec", f"must be a fapf_core.RobotSpec, got {spec!r:.80}")
        return
    for name in ("tau_max", "v_max", "wheel_radius", "half_track", "radius", "accel_max"):
        value = getattr(spec, name)
        if name == "accel_max" and value is None:
            continue
        if c.array(f"RobotSpec.{name}", value, (b,), "float"):
            c.where(f"RobotSpec.{name}", value, value <= 0, "must be positive")
    if spec.accepts not in get_args(CommandKind):
        c.fail("RobotSpec.accepts", f"= {spec.accepts!r}, expected one of {get_args(CommandKind)}")


def _observation(c: _Checks, obs: Any, ctx: Context, _: float) -> None:
    if not c.type(obs, Observation):
        return
    b = c.batch
    for name, shape in (("t", (b,)), ("velocity", (b, 2)), ("goal", (b, 2))):
        c.array(f"Observation.{name}", getattr(obs, name), shape, "float")
    if c.array("Observation.pose", obs.pose, (b, 3), "float"):
        c.wrapped("Observation.pose heading", obs.pose[:, 2])
    if c.array("Observation.ir_angles", obs.ir_angles, (b, None), "float"):
        c.wrapped("Observation.ir_angles", obs.ir_angles)
    k = obs.ir_angles.shape[-1] if isinstance(obs.ir_angles, np.ndarray) else None
    ranges = c.array("Observation.ir", obs.ir, (b, k), "float")
    if c.array("Observation.ir_max", obs.ir_max, (b,), "float") and ranges:
        outside = (obs.ir < 0) | (obs.ir > obs.ir_max[:, None])
        what = "must lie in [0, ir_max] (m from the body's edge; ir_max where nothing is seen)"
        c.where("Observation.ir", obs.ir, outside, what)
    if obs.ir_groups is not None:
        c.array("Observation.ir_groups", obs.ir_groups, (4, b, k), "bool")


def _reference(c: _Checks, ref: Any, ctx: Context, _: float) -> None:
    if not c.type(ref, Reference):
        return
    b, v_max = c.batch, ctx.spec.v_max
    if c.array("Reference.v", ref.v, (b,), "float"):
        too_fast = np.abs(ref.v) > v_max * (1 + TOLERANCE)
        c.where(
            "Reference.v", ref.v, too_fast, lambda e: f"exceeds ctx.spec.v_max = {v_max[e]:.6g}"
        )
    if c.array("Reference.theta", ref.theta, (b,), "float"):
        c.wrapped("Reference.theta", ref.theta)
    if not isinstance(ref.extras, dict):
        c.fail(
            "Reference.extras", f"must be a dict of (B,) arrays, got {type(ref.extras).__name__}"
        )
        return
    for key, value in ref.extras.items():
        name = f"Reference.extras[{key!r}]"
        if not isinstance(key, str) or not key.isidentifier():
            c.fail(name, "needs a name that can be a column: an identifier-like string")
        elif c.array(name, value, (b,), "number") and value.dtype.kind == "f":
            c.where(name, value, np.isnan(value), "is NaN")


def _command(c: _Checks, cmd: Any, ctx: Context, _: float) -> None:
    if not c.type(cmd, Command):
        return
    spec = ctx.spec
    if cmd.kind != spec.accepts:
        c.fail("Command.kind", f"= {cmd.kind!r}, but the robot accepts {spec.accepts!r}")
    elif c.array("Command.values", cmd.values, (c.batch, 2), "float"):
        if cmd.kind == "torque":
            limit, unit, what = spec.tau_max, "N m", "ctx.spec.tau_max"
        else:
            limit, unit = spec.v_max / spec.wheel_radius, "rad/s"
            what = "ctx.spec.v_max / ctx.spec.wheel_radius"
        over = np.abs(cmd.values) > limit[:, None] * (1 + TOLERANCE)
        text = lambda e: f"exceeds the robot's limit {what} = {limit[e]:.6g} {unit}"  # noqa: E731
        c.where("Command.values", cmd.values, over, text)


def _truth(c: _Checks, truth: Any, ctx: Context, _: float) -> None:
    if not c.type(truth, Truth):
        return
    b = c.batch
    if c.array("Truth.pose", truth.pose, (b, 3), "float"):
        c.wrapped("Truth.pose heading", truth.pose[:, 2])
    c.array("Truth.collided", truth.collided, (b,), "bool")
    c.array("Truth.clearance", truth.clearance, (b,), "float")


CHECKS = {
    "reset": _context,
    "sense": _observation,
    "plan": _reference,
    "control": _command,
    "truth": _truth,
}


def check_call(method: str, value: Any, ctx: Any, batch: int, dt: float) -> list[Finding]:
    """The findings on what `method` returned (`ctx`: the context of the run)."""
    checks = _Checks(method, batch)
    CHECKS[method](checks, value, ctx, dt)
    return checks.found


def outputs(value: Any) -> dict[str, np.ndarray]:
    """Copies of the arrays of one call's output by name, batch axis first (to compare runs)."""
    prefix = type(value).__name__
    out = {}
    for field in fields(value):
        item = getattr(value, field.name)
        if field.name == "ir_groups":  # batch axis second, and filled in by Observation itself
            continue
        items = item.items() if isinstance(item, dict) else [(None, item)]
        for key, array in items:
            if isinstance(array, np.ndarray):
                suffix = "" if key is None else f"[{key!r}]"
                out[f"{prefix}.{field.name}{suffix}"] = array.copy()
    return out
