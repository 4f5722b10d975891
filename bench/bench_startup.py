"""Start-up: how long until the first control period, with a warm and a cold kernel cache, and
what pool and Dask workers pay before their first rollout.  Prints Markdown tables.

(a) `fapf run ushape` up to its first step (the command's imports, plugin registry and
    construction, one control period), fresh processes with the kernels in the disk cache;
    target <= 1.5 s.  Best of `--repeats`; wall and CPU time (on a shared machine the CPU time
    is the steadier figure).
(b) The same with an empty cache (NUMBA_CACHE_DIR pointing at a new folder): the first run
    after install, which compiles what it needs (jit.COMPILE_SECONDS should match), for each
    scheme of the paper, one after another in one process; then a second process loading them.
(c) Workers: a 2-worker process pool (fork) whose parent ran one period first (what
    `fapf study run` and `fapf tune --executor pool` do, `study.worker.prime`) or did not, and a
    Dask LocalCluster (spawned workers): per worker, the time of its first one-period rollout of
    the three schemes and how many kernels it compiled.  With `--cold`, the pool cases run once
    more with an empty cache: a primed parent compiles once for all workers, an unprimed pool
    compiles in every worker.

    .venv/bin/python bench/bench_startup.py [--repeats 3] [--cold]

Every case runs in a fresh process (the script calls itself with `--case`).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from typing import Any

SCHEMES = {"APF-PID": ("apf", "pid"), "FAPF-PID": ("fapf", "pid"), "FAPF-FC": ("fapf", "fuzzy")}
STEP = 0.05  # s: one control period


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def case_first_step(schemes: list[str]) -> dict[str, Any]:
    """In this fresh process: the CLI's imports, then per scheme plugins and one period."""
    start = time.perf_counter()
    import fapf_core.cli  # noqa: F401 - what `fapf run` imports
    from fapf_core.build import make
    from fapf_core.episode import LoopSettings, run_episode
    from fapf_core.registry import get_registry
    from fapf_core.scenario import load_scenario

    imported = time.perf_counter()
    get_registry()
    registry = time.perf_counter()
    steps = {}
    for label in schemes:
        planner, controller = SCHEMES[label]
        t = time.perf_counter()
        names = (("robot", "sim"), ("planner", planner), ("controller", controller))
        robot, planner_, controller_ = (make(kind, name, [{}], seed=[0]) for kind, name in names)
        settings = LoopSettings(record=False, max_time=STEP)
        run_episode(load_scenario("ushape"), robot, planner_, controller_, settings)
        steps[label] = time.perf_counter() - t
    return {
        "import": imported - start,
        "registry": registry - imported,
        "steps": steps,
        "total": time.perf_counter() - start,
        "cpu": _cpu(),
    }


def first_rollout(_: Any = None) -> dict[str, Any]:
    """In a worker: one period of each scheme; its time and how many kernels it compiled."""
    from numba.core import event

    from fapf_core.build import rollout
    from fapf_core.episode import LoopSettings
    from fapf_core.scenario import load_scenario

    class Count(event.Listener):
        compiled = 0

        def on_start(self, event: event.Event) -> None:
            Count.compiled += 1

        def on_end(self, event: event.Event) -> None:
            """Counted at the start."""

    listener = Count()
    event.register("numba:compile", listener)
    start, cpu = time.perf_counter(), _cpu()
    for planner, controller in SCHEMES.values():
        names = {"robot": "sim", "planner": planner, "controller": controller}
        params: dict[str, list[dict[str, Any]]] = {role: [{}] for role in names}
        settings = LoopSettings(record=False, max_time=STEP)
        rollout(load_scenario("ushape"), names, params, [0], settings)
    event.unregister("numba:compile", listener)
    seconds, cpu = time.perf_counter() - start, _cpu() - cpu
    time.sleep(0.5)  # keep this worker busy, so that the other task goes to the other worker
    return {"pid": os.getpid(), "seconds": seconds, "cpu": cpu, "compiled": Count.compiled}


def case_pool(primed: bool) -> dict[str, Any]:
    from fapf_core.scenario import load_scenario
    from fapf_core.study.executor import open_executor
    from fapf_core.study.worker import prime

    start = time.perf_counter()
    if primed:
        for planner, controller in SCHEMES.values():
            names = {"robot": "sim", "planner": planner, "controller": controller}
            prime(load_scenario("ushape"), names, {role: {} for role in names})
    parent = time.perf_counter() - start
    with open_executor("pool", 2, None) as pool:
        workers = list(pool.run(first_rollout, [0, 1]))
    return {"parent": parent, "workers": workers}


def case_dask() -> dict[str, Any]:
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with cluster, Client(cluster) as client:
        results = client.run(first_rollout)
    return {"parent": 0.0, "workers": list(results.values())}


def run_case(args: list[str], cache: str | None = None) -> dict[str, Any]:
    """Run this script with `--case ...` in a fresh process (kernel cache `cache`, if given)."""
    env = dict(os.environ)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, __file__, "--case", *args], env=env, capture_output=True, text=True
    )
    if done.returncode:
        raise RuntimeError(done.stderr)
    result = json.loads(done.stdout.splitlines()[-1])
    result["process"] = time.perf_counter() - start
    return result


def _first_step_table(repeats: int) -> None:
    run_case(["first-step", *SCHEMES])  # the source tree's cache warm for every scheme
    runs = [run_case(["first-step", "APF-PID"]) for _ in range(repeats)]
    best = min(runs, key=lambda r: r["process"])
    print("(a) `fapf run ushape` up to its first step, warm kernel cache (target <= 1.5 s)\n")
    print("| part | wall s |\n|---|---:|")
    print(f"| import fapf_core.cli (and what it imports) | {best['import']:.2f} |")
    print(f"| plugin registry (loads every plugin module) | {best['registry']:.2f} |")
    print(f"| plugins built, reset, first period | {best['steps']['APF-PID']:.2f} |")
    print(f"| **whole process** (interpreter start to exit) | **{best['process']:.2f}** |")
    print(f"| its CPU time | {best['cpu']:.2f} |")
    start = time.perf_counter()
    subprocess.run(
        [os.path.join(os.path.dirname(sys.executable), "fapf"), "run", "ushape"],
        capture_output=True,
        check=True,
    )
    print(
        f"| for reference: the whole `fapf run ushape` (1,087 periods) | "
        f"{time.perf_counter() - start:.2f} |"
    )


def _cold_table() -> None:
    with tempfile.TemporaryDirectory() as cache:
        cold = run_case(["first-step", *SCHEMES], cache)
        warm = run_case(["first-step", *SCHEMES], cache)
    print("\n(b) First run after install: an empty kernel cache, then a second process\n")
    print(
        "| scheme (in this order, one process) | cold: compile + first period s | "
        "warm: load + first period s |\n|---|---:|---:|"
    )
    for label in SCHEMES:
        print(f"| {label} | {cold['steps'][label]:.2f} | {warm['steps'][label]:.2f} |")
    print(
        f"| whole process (wall / CPU) | {cold['process']:.1f} / {cold['cpu']:.1f} | "
        f"{warm['process']:.1f} / {warm['cpu']:.1f} |"
    )


def _workers_table(cold: bool) -> None:
    cases: list[tuple[str, list[str], str | None]] = [
        ("process pool (fork), parent primed", ["pool", "primed"], None),
        ("process pool (fork), parent not primed", ["pool", "unprimed"], None),
        ("Dask LocalCluster (spawn)", ["dask"], None),
    ]
    folders = []
    if cold:
        for label, args in (("primed", ["pool", "primed"]), ("not primed", ["pool", "unprimed"])):
            folders.append(tempfile.TemporaryDirectory())
            cases.append((f"pool, empty cache, parent {label}", args, folders[-1].name))
    print("\n(c) Workers before their first rollout (one period of each scheme), 2 workers\n")
    print("| case | parent s | per worker: wall s, CPU s, kernels compiled |\n|---|---:|---|")
    for label, args, cache in cases:
        result = run_case(args, cache)
        cells = ", ".join(
            f"{w['seconds']:.2f} / {w['cpu']:.2f} / {w['compiled']}" for w in result["workers"]
        )
        print(f"| {label} | {result['parent']:.2f} | {cells} |")
    for folder in folders:
        folder.cleanup()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cold", action="store_true", help="also the pool cases with an empty cache")
    ap.add_argument("--case", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        kind, *rest = args.case
        if kind == "first-step":
            result = case_first_step(rest)
        elif kind == "pool":
            result = case_pool(rest == ["primed"])
        else:
            result = case_dask()
        print(json.dumps(result))
        return
    _first_step_table(args.repeats)
    _cold_table()
    _workers_table(args.cold)
    print(f"\nload average during the run: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
