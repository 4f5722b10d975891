"""The loop's compiled path: every period of a batch in one compiled call, when all three plugins
have kernels for theirs (`compiled()` of interfaces.Robot, Planner and Controller).

A Python period costs some tens of µs whatever the batch (a call per plugin method, each with its
arguments, plus the arrays of an Observation, a Reference and a Command); here the periods run
in a loop compiled for the three plugins' kernels, which numba inlines, and come back to Python
only every CHUNK robot-periods (so that Ctrl-C and trial timeouts still act) or when the batch
ends.  The results are those of the Python loop bit for bit: the same kernels in the same order.

The loop is compiled once per combination of kernels and cached on disk like every kernel: its
cache entry is named after a digest of the source files of the kernels it calls, so that editing
a plugin's kernel compiles a new loop instead of loading a stale one.
"""

from __future__ import annotations

import hashlib
import inspect
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .endings import bookkeeping
from .interfaces import Compiled, Controller, Observation, Planner, Robot
from .jit import kernel
from .world_kernels import goal_position, unpack

Array = np.ndarray
CHUNK = 200_000  # robot-periods per compiled call


def _unbound(*args: Any) -> None:
    """A role kernel of the template `_periods`: each compiled loop binds its own."""
    raise TypeError("the template of the compiled loop runs only with its kernels bound")


SENSE = ACT = TRUTH = PLAN = CONTROL = _unbound


def _periods(robot: Any, planner: Any, controller: Any, loop: Any, first: int, last: int) -> int:
    """Periods first .. last - 1 of the batch, each as the Python loop runs it (episode.py);
    returns last, or minus the periods done once no episode runs."""
    times, pose, velocity, ir, goal, v, theta, command = loop[:8]
    true_pose, collided, clearance, state, limits, goal_now, dt, values, index = loop[8:]
    w = unpack(values, index)
    for k in range(first, last):
        SENSE(robot, times, pose, velocity, ir, goal)
        PLAN(planner, times, pose, velocity, ir, goal, v, theta)
        CONTROL(controller, v, theta, times, pose, velocity, ir, goal, command)
        ACT(robot, command)
        TRUTH(robot, true_pose, collided, clearance)
        t = (k + 1) * dt
        goal_now[0], goal_now[1] = goal_position(w, t)
        args = (true_pose, collided, clearance, pose, velocity, v, theta, command)
        if bookkeeping(state, limits, k + 1, t, goal_now, *args) == 0:
            return -(k + 1)
    return last


_loops: dict[tuple[Callable[..., Any], ...], Callable[..., int]] = {}


def _source(fn: Callable[..., Any]) -> bytes:
    """The source file of a kernel (or of the function it compiles)."""
    path = inspect.getsourcefile(getattr(fn, "py_func", fn))
    return b"" if path is None else Path(path).read_bytes()


def _compiled_periods(roles: tuple[Callable[..., Any], ...]) -> Callable[..., int]:
    """`_periods` compiled with `roles` (sense, act, truth, plan, control) as its kernels."""
    found = _loops.get(roles)
    if found is None:
        digest = hashlib.sha256()
        for fn in roles:
            digest.update(f"{fn.__module__}.{fn.__qualname__}".encode() + _source(fn))
        names = dict(zip(("SENSE", "ACT", "TRUTH", "PLAN", "CONTROL"), roles, strict=True))
        code = _periods.__code__
        fn = types.FunctionType(code, {**_periods.__globals__, **names}, "_periods")
        fn.__qualname__ = f"periods_{digest.hexdigest()[:16]}"  # its cache entry's name
        found = _loops[roles] = kernel(fn)
    return found


class CompiledLoop:
    """The periods of one batch, run by the compiled loop in chunks."""

    def __init__(
        self,
        parts: tuple[Compiled, Compiled, Compiled],
        obs: Observation,
        state: Array,
        limits: Array,
        world: Any,
        dt: float,
    ) -> None:
        robot, planner, controller = parts
        self.periods = _compiled_periods((*robot.kernels, *planner.kernels, *controller.kernels))
        self.arrays = (robot.arrays, planner.arrays, controller.arrays)
        n, rays = obs.ir.shape
        self.loop = (
            *(np.empty(n), np.empty((n, 3)), np.empty((n, 2)), np.empty((n, rays))),
            *(np.empty((n, 2)), np.empty(n), np.empty(n), np.empty((n, 2))),
            *(np.empty((n, 3)), np.empty(n, dtype=bool), np.empty(n), state, limits),
            *(np.empty(2), float(dt), *world.packed),
        )
        self.chunk = max(1, CHUNK // n)

    def run(self, first: int, last: int) -> tuple[int, bool]:
        """Periods first .. last - 1, or until every episode ended; returns the periods done
        and whether any episode still runs."""
        done = first
        while done < last:
            end = min(done + self.chunk, last)
            done = self.periods(*self.arrays, self.loop, done, end)
            if done < 0:
                return -done, False
        return done, True


def compiled_loop(
    robot: Robot,
    planner: Planner,
    controller: Controller,
    obs: Observation,
    state: Array,
    limits: Array,
    world: Any,
    dt: float,
) -> CompiledLoop | None:
    """The compiled loop of a batch whose first period ran in Python (observing `obs`), or None
    where a plugin has no kernels for its period."""
    parts = (robot.compiled(), planner.compiled(obs), controller.compiled(obs))
    if parts[0] is None or parts[1] is None or parts[2] is None:
        return None
    return CompiledLoop((parts[0], parts[1], parts[2]), obs, state, limits, world, dt)
