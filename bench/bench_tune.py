"""Benchmark `fapf tune`: wall time of tuning the 24 FLC parameters (FAPF-FC on the U-shape).

The issue's case: PSO with 30 particles x 50 iterations, one episode seed (one rollout of
B = 30 episodes per iteration), every tunable parameter of the `fuzzy` controller, planner
`fapf`, default objective weights; target <= 10 s on the 2-core machine.  Timers (about 1 us
per call) show where the time goes: the first period of each rollout, in Python (which builds
the FLC tables its episodes need), the controller's kernels for the compiled loop (all the other
FLC tables), the compiled loop, plugin construction, and the optimiser's ask/tell.  Then the
same tuning again with its rollouts on a process pool (`fapf tune --executor pool`) and on
threads (`--executor threads`: the compiled loop releases the GIL), each of which must find the
same point, and once more with adaptive capping (`fapf tune --cap 1.5`): its best point is
scored again without the cap, to show what the speed costs in the result.  Last, a few
iterations of the robust tuning that made `studies/tuned/fapf_fc.toml` (four scenarios x two
loads x two seeds, 16 particles): in this process and on the pool, where each scenario is one
rollout and the longest goes first.

    .venv/bin/python bench/bench_tune.py [--iterations 50] [--swarm 30] [--scenario ushape]
                                         [--workers 2] [--cap 1.5]

Prints Markdown tables.  Fewer iterations give a quicker, rougher figure (per iteration times
are reported too).
"""

from __future__ import annotations

import argparse
import functools
import platform
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

import fapf_core.build as build_module
import fapf_core.episode as episode_module
import fapf_core.fused as fused_module
from fapf_core.registry import get_registry
from fapf_core.study.executor import open_executor
from fapf_core.tune import prepare, tune

PLUGINS = {"planner": "fapf", "controller": "fuzzy"}
ROBUST = ["ushape", "gnron", "static_moving", "maze"]  # studies/tuned/README.md's command

TIMES: dict[str, float] = defaultdict(float)
CALLS: dict[str, int] = defaultdict(int)


def _timed(label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            TIMES[label] += time.perf_counter() - start
            CALLS[label] += 1

    return wrapper


@contextmanager
def instrumented(planner: str, controller: str, optimizer: str) -> Iterator[None]:
    """Wrap the plugin methods and the objective's rollout/construction with timers."""
    reg = get_registry()
    targets = [
        (episode_module._PythonLoop, "run", "first period, in Python (FLC tables it needs)"),
        (reg.get("controller", controller), "compiled", "controller's kernels (all FLC tables)"),
        (fused_module.CompiledLoop, "run", "compiled loop (the other periods)"),
        (reg.get("optimizer", optimizer), "ask", "optimiser ask"),
        (reg.get("optimizer", optimizer), "tell", "optimiser tell"),
        (build_module, "run_episode", "rollout (run_episode)"),
        (build_module, "make", "plugin construction"),
    ]
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in targets]
    for owner, name, label in targets:
        setattr(owner, name, _timed(label, getattr(owner, name)))
    try:
        yield
    finally:
        for owner, name, original in saved:
            setattr(owner, name, original)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=50)
    ap.add_argument("--swarm", type=int, default=30)
    ap.add_argument("--scenario", default="ushape")
    ap.add_argument("--workers", type=int, default=2, help="pool workers (1: skip that run)")
    ap.add_argument("--cap", type=float, default=1.5, help="capping factor (0: skip that run)")
    ap.add_argument(
        "--robust", type=int, default=2, help="iterations of the shipped robust tuning (0: skip)"
    )
    args = ap.parse_args()
    with instrumented("fapf", "fuzzy", "pso"):
        result, wall = _tune(args)
    _report(args, result, wall)
    print("\n| the same tuning | wall time | speed-up | best point | its fitness |")
    print("|---|---|---|---|---|")
    print(f"| in this process | {wall:.1f} s | 1.00x | | {result.best['fitness']:.4f} |")
    for executor, where in (("pool", "process pool"), ("threads", "threads")):
        if args.workers < 2:
            break
        with open_executor(executor, args.workers, None) as pool:
            pooled, pool_wall = _tune(args, pool)
        same = "the same" if np.array_equal(pooled.optimum.x, result.optimum.x) else "DIFFERENT"
        print(
            f"| {where} ({args.workers} workers) | {pool_wall:.1f} s | "
            f"{wall / pool_wall:.2f}x | {same} | {pooled.best['fitness']:.4f} |"
        )
    if args.cap:
        capped, cap_wall = _tune(args, cap=args.cap)
        print(
            f"| capped at {args.cap:g}x the fastest arrival | {cap_wall:.1f} s | "
            f"{wall / cap_wall:.2f}x | its own | {_uncapped(args, capped.optimum.x):.4f} "
            "(scored again without the cap) |"
        )
    if args.robust and args.workers > 1:
        _robust(args)


def _tune(args: argparse.Namespace, executor: Any = None, cap: float | None = None) -> Any:
    start = time.perf_counter()
    result = tune(
        [args.scenario],
        PLUGINS,
        names=["controller"],
        seeds=[0],
        settings={"swarm_size": args.swarm},
        iterations=args.iterations,
        progress=True,
        executor=executor,
        cap=cap,
    )
    return result, time.perf_counter() - start


def _robust(args: argparse.Namespace) -> None:
    """The shipped FAPF-FC tuning's set-up for a few iterations, in process and on the pool."""
    options: dict[str, Any] = {
        "params": {"robot": {"ir_noise_std": 0.02}},
        "names": ["controller"],
        "seeds": [0, 1],
        "vary": {"robot.payload_mass": [0.0, 50.0]},
        "settings": {"swarm_size": 16},
        "iterations": args.robust,
        "progress": True,
    }
    print(f"\nThe robust tuning of studies/tuned/fapf_fc.toml, {args.robust} iterations")
    print(f"({', '.join(ROBUST)} x 2 loads x 2 seeds, 16 particles: B = 64 per scenario)\n")
    print("| where | wall time | per iteration | speed-up | best point |\n|---|---|---|---|---|")
    start = time.perf_counter()
    alone = tune(ROBUST, PLUGINS, **options)
    wall = time.perf_counter() - start
    print(f"| in this process | {wall:.1f} s | {wall / args.robust:.1f} s | 1.00x | |")
    with open_executor("pool", args.workers, None) as pool:
        start = time.perf_counter()
        pooled = tune(ROBUST, PLUGINS, executor=pool, **options)
        pool_wall = time.perf_counter() - start
    same = "the same" if np.array_equal(pooled.optimum.x, alone.optimum.x) else "DIFFERENT"
    print(
        f"| process pool ({args.workers} workers) | {pool_wall:.1f} s | "
        f"{pool_wall / args.robust:.1f} s | {wall / pool_wall:.2f}x | {same} |"
    )


def _uncapped(args: argparse.Namespace, x: np.ndarray) -> float:
    """The fitness of point x with no cap (the same objective the uncapped tuning used)."""
    objective = prepare([args.scenario], PLUGINS, names=["controller"], seeds=[0]).objective
    return float(objective(x[None, :])[0])


def _report(args: argparse.Namespace, result: Any, wall: float) -> None:
    it = result.optimum.iterations
    loop = TIMES["rollout (run_episode)"]
    parts = [
        "first period, in Python (FLC tables it needs)",
        "controller's kernels (all FLC tables)",
        "compiled loop (the other periods)",
    ]
    rest = loop - sum(TIMES[p] for p in parts)
    print(f"\n{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    dims, n = len(result.optimum.x), args.swarm
    print(f"\nTuning the {dims} `fuzzy` parameters, FAPF-FC on `{args.scenario}`,")
    print(f"PSO {n} particles x {it} iterations, one seed (B = {n} per rollout)\n")
    print("| measure | value |\n|---|---|")
    print(f"| wall time | {wall:.1f} s (target <= 10 s) |")
    print(f"| per iteration | {wall / it:.2f} s |")
    base, best = result.baseline["fitness"], result.best["fitness"]
    print(f"| fitness base -> best | {base:.4f} -> {best:.4f} |")
    print("\n| where the time goes | s | share |\n|---|---|---|")
    rows = [(p, TIMES[p]) for p in parts] + [("rest of the rollout (set-up, metrics)", rest)]
    rows += [(k, TIMES[k]) for k in ("plugin construction", "optimiser ask", "optimiser tell")]
    rows.append(("other (objective, bookkeeping)", wall - loop - sum(t for _, t in rows[-3:])))
    for label, seconds in rows:
        print(f"| {label} | {seconds:.2f} | {100 * seconds / wall:.1f} % |")


if __name__ == "__main__":
    main()
