"""Robot-steps per second of the whole FAPF-FC loop (planner 'fapf', controller 'fuzzy').

The world of bench_loop.py (five IR rays, 20 circular obstacles, dynamic model), one episode
(target >= 30,000 steps/s) and a batch of 256 (target >= 1,000,000 robot-steps/s), in one thread
and as two batches of 128 on two threads (both cores); FAPF-PID timed alongside for reference,
and ir-sim 2.12 on the world of bench_loop.py in the same run.  Prints a Markdown table.
Run: .venv/bin/python bench/bench_fapf_fc.py
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from bench_loop import irsim_steps_per_second, scenario

from fapf_core.build import make
from fapf_core.episode import EpisodeResult, LoopSettings, run_episode


def _batch(controller: str, batch: int, first_seed: int = 0) -> tuple[Any, Any, Any]:
    """Robot, planner and controller of a batch, default parameters, distinct seeds."""
    seeds = list(range(first_seed, first_seed + batch))
    names = (("robot", "sim"), ("planner", "fapf"), ("controller", controller))
    robot, planner, ctrl = (make(kind, name, [{}] * batch, seed=seeds) for kind, name in names)
    return robot, planner, ctrl


def _run(plugins: tuple[Any, Any, Any]) -> EpisodeResult:
    return run_episode(scenario(), *plugins, LoopSettings(record=False))


def loop(controller: str, batch: int, threads: int = 1, repeats: int = 3) -> float:
    """Best robot-steps per second over `repeats` runs of `batch` episodes, split into
    `threads` batches run at once on threads (the compiled loop releases the GIL)."""
    best = 0.0
    part = batch // threads
    for _ in range(repeats):
        parts = [_batch(controller, part, k * part) for k in range(threads)]
        start = time.perf_counter()
        with ThreadPoolExecutor(threads) as pool:
            runs = list(pool.map(_run, parts))
        elapsed = time.perf_counter() - start
        steps = sum(int(r.end_step.max()) * r.batch for r in runs)
        best = max(best, steps / elapsed)
    return best


def main() -> None:
    print("| loop (planner fapf, sim robot) | B | threads | robot-steps / s |")
    print("|---|---:|---:|---:|")
    for controller, label in (("fuzzy", "FAPF-FC"), ("pid", "FAPF-PID")):
        for batch, threads in ((1, 1), (256, 1), (256, 2)):
            rate = loop(controller, batch, threads)
            print(f"| {label} | {batch} | {threads} | {rate:,.0f} |")
    peer = irsim_steps_per_second()
    print(
        f"| ir-sim 2.12, one robot ('dash') | 1 | 1 | {peer:,.0f} |"
        if peer
        else "| ir-sim | - | - | not installed |"
    )
    print("\ntargets: FAPF-FC B = 1 >= 30,000 steps/s; B = 256 >= 1,000,000 robot-steps/s")


if __name__ == "__main__":
    main()
