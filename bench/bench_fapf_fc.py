"""Robot-steps per second of the whole FAPF-FC loop (planner 'fapf', controller 'fuzzy').

The world of bench_loop.py (five IR rays, 20 circular obstacles, dynamic model), one episode
(target >= 30,000 steps/s) and a batch of 256 (target >= 1,000,000 robot-steps/s), with the time
spent inside the controller; FAPF-PID timed alongside for reference, and ir-sim 2.12 on the
world of bench_loop.py in the same run.  Prints a Markdown table.
Run: .venv/bin/python bench/bench_fapf_fc.py
"""

from __future__ import annotations

import time

import numpy as np
from bench_loop import irsim_steps_per_second, scenario

from fapf_core.build import make
from fapf_core.episode import LoopSettings, run_episode
from fapf_core.interfaces import Command, Controller, Observation, Reference


def _timed(controller: Controller) -> list[float]:
    """Wrap `controller.control` to add its wall time to the returned one-element list."""
    spent = [0.0]
    control = controller.control

    def timed(ref: Reference, obs: Observation) -> Command:
        start = time.perf_counter()
        command = control(ref, obs)
        spent[0] += time.perf_counter() - start
        return command

    controller.control = timed  # type: ignore[method-assign]
    return spent


def loop(controller: str, batch: int, repeats: int = 3) -> tuple[float, float]:
    """Best robot-steps per second and the controller's µs per step, over `repeats` runs."""
    best_rate, best_ctrl = 0.0, np.inf
    for _ in range(repeats):
        seeds = list(range(batch))
        names = (("robot", "sim"), ("planner", "fapf"), ("controller", controller))
        robot, planner, ctrl = (make(kind, name, [{}] * batch, seed=seeds) for kind, name in names)
        spent = _timed(ctrl)
        start = time.perf_counter()
        result = run_episode(scenario(), robot, planner, ctrl, LoopSettings(record=False))
        elapsed = time.perf_counter() - start
        steps = int(result.end_step.max())
        best_rate = max(best_rate, steps * batch / elapsed)
        best_ctrl = min(best_ctrl, spent[0] / steps)
    return best_rate, best_ctrl


def main() -> None:
    print("| loop (planner fapf, sim robot) | B | robot-steps / s | controller µs / step |")
    print("|---|---:|---:|---:|")
    for controller, label in (("fuzzy", "FAPF-FC"), ("pid", "FAPF-PID")):
        for batch in (1, 256):
            rate, ctrl = loop(controller, batch)
            print(f"| {label} | {batch} | {rate:,.0f} | {ctrl * 1e6:,.1f} |")
    peer = irsim_steps_per_second()
    print(
        f"| ir-sim 2.12, one robot ('dash') | 1 | {peer:,.0f} | |"
        if peer
        else "| ir-sim | - | not installed | |"
    )
    print("\ntargets: FAPF-FC B = 1 >= 30,000 steps/s; B = 256 >= 1,000,000 robot-steps/s")


if __name__ == "__main__":
    main()
