"""Benchmark fapf's optimisers against pyswarms 1.3 in one run; prints Markdown tables.

(a) Overhead per iteration: 30 particles x 30 dimensions on the sphere, each run a fresh
    optimiser for `--iterations` iterations (so the swarm never collapses into subnormal numbers,
    which slow every float operation).  A run is timed from its first evaluation to its result:
    construction is a one-off, not overhead per iteration (pyswarms' constructor sets up logging,
    ~2 ms, which would add 6 µs to each of 300 iterations).  The objective's own time is measured
    around each call and subtracted, so the figure is the optimiser's bookkeeping alone.  Median
    over `--repeats`.
(b) Median best fitness over `--seeds` seeds with the same budget (particles x iterations) on
    sphere, Rosenbrock and Rastrigin in 10-D and 30-D, and on a sphere whose minimum sits on a
    corner of the box (tuned gains often sit on a bound).  pyswarms gets the same coefficients
    as our default (Clerc's constriction: w = 0.729, c1 = c2 = 1.49445) and runs once with its
    default bound handling ('periodic': a particle leaving one side re-enters at the other) and
    once with 'nearest' (clip to the bound, as our default does).  Our PSO also runs once
    configured like pyswarms' default: periodic bounds and no velocity clamp (vmax = 1e6).

pyswarms draws from numpy's global generator, so it is seeded with np.random.seed here; fapf's
optimisers take `seed=` and use their own generator.

    .venv/bin/python bench/bench_optimizers.py [--seeds 25] [--iterations 300] [--repeats 30]

25 seeds rather than 10 by default: on Rastrigin the median of 10 seeds still moves by +-1.5.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import platform
import tempfile
import time
from collections.abc import Callable

import numpy as np
from fapf_plugins.optimizers import DE, PSO
from fapf_plugins.optimizers._base import minimize

Objective = Callable[[np.ndarray], np.ndarray]
SCRATCH = tempfile.gettempdir()
COEFFS = {"c1": 1.49445, "c2": 1.49445, "w": 0.729}


def sphere(x: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", x, x)


def rosenbrock(x: np.ndarray) -> np.ndarray:
    return (100.0 * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1.0 - x[:, :-1]) ** 2).sum(axis=1)


def rastrigin(x: np.ndarray) -> np.ndarray:
    return 10.0 * x.shape[1] + (x * x - 10.0 * np.cos(2.0 * np.pi * x)).sum(axis=1)


def corner_sphere(x: np.ndarray) -> np.ndarray:
    """The sphere moved so that its minimum (0) is the box's upper corner (5.12, ..., 5.12)."""
    return sphere(x - 5.12)


FUNCTIONS = {  # function: its box
    "sphere": (sphere, (-5.12, 5.12)),
    "rosenbrock": (rosenbrock, (-5.0, 10.0)),
    "rastrigin": (rastrigin, (-5.12, 5.12)),
    "corner sphere": (corner_sphere, (-5.12, 5.12)),
}


def _ours(cls: type, **settings: object) -> Callable[..., float]:
    size = "swarm_size" if cls is PSO else "population_size"

    def run(fun: Objective, dim: int, lo: float, hi: float, n: int, iters: int, seed: int) -> float:
        opt = cls([lo] * dim, [hi] * dim, {size: n, "iterations": iters, **settings}, seed=seed)
        return minimize(opt, fun).fun

    return run


def _pyswarms(bh_strategy: str) -> Callable[..., float]:
    with contextlib.chdir(SCRATCH):  # its import and constructor open report.log where they run
        import pyswarms

    def run(fun: Objective, dim: int, lo: float, hi: float, n: int, iters: int, seed: int) -> float:
        np.random.seed(seed)
        bounds = (np.full(dim, lo), np.full(dim, hi))
        with contextlib.chdir(SCRATCH):
            opt = pyswarms.single.GlobalBestPSO(
                n, dim, COEFFS, bounds=bounds, bh_strategy=bh_strategy
            )
        return float(opt.optimize(fun, iters, verbose=False)[0])

    return run


PYSWARMS_DEFAULT = "pyswarms 1.3 GlobalBestPSO, periodic bounds (default)"
CONTENDERS = {
    "fapf PSO (gbest, constriction)": _ours(PSO),
    "fapf PSO (ring, k=1)": _ours(PSO, topology="ring"),
    "fapf PSO (gbest, periodic bounds, no clamp: like pyswarms' default)": _ours(
        PSO, bounds="periodic", vmax=1e6
    ),
    "fapf DE (best1bin)": _ours(DE),
    PYSWARMS_DEFAULT: _pyswarms("periodic"),
    "pyswarms 1.3 GlobalBestPSO, nearest bounds": _pyswarms("nearest"),
}


class Timed:
    """Wraps an objective: notes when it was first called and adds up the time spent inside."""

    def __init__(self, fun: Objective) -> None:
        self.fun, self.seconds, self.first = fun, 0.0, 0.0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        t = time.perf_counter()
        self.first = self.first or t
        y = self.fun(x)
        self.seconds += time.perf_counter() - t
        return y


def overhead_us(run: Callable[..., float], iters: int, seed: int) -> float:
    """One run's (time from the first evaluation - objective time) / iterations, in µs."""
    objective = Timed(sphere)
    run(objective, 30, -5.12, 5.12, 30, iters, seed)
    return (time.perf_counter() - objective.first - objective.seconds) / iters * 1e6


def calibration_us() -> float:
    """What one numpy call on a 30 x 30 array costs on this machine, for scale."""
    a, b, out = np.ones((30, 30)), np.ones((30, 30)), np.empty((30, 30))
    t = time.perf_counter()
    for _ in range(100_000):
        np.subtract(a, b, out=out)
    return (time.perf_counter() - t) / 100_000 * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=25)
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=30)
    args = ap.parse_args()
    logging.disable(logging.CRITICAL)  # pyswarms logs every run

    print(f"Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, ")
    print(f"one numpy call on a 30x30 array: {calibration_us():.2f} µs\n")
    print(f"(a) Optimiser overhead, 30 particles x 30 dims, {args.iterations} iterations per run")
    print("(target for fapf PSO: <= 10 µs)\n")
    samples: dict[str, list[float]] = {name: [] for name in CONTENDERS}
    for seed in range(args.repeats):  # interleaved, so all see the same machine load
        for name, run in CONTENDERS.items():
            samples[name].append(overhead_us(run, args.iterations, seed))
    reference = float(np.median(samples[PYSWARMS_DEFAULT]))
    print("| optimiser | µs / iteration | speed-up vs pyswarms default |\n|---|---:|---:|")
    for name, times in samples.items():
        us = float(np.median(times))
        print(f"| {name} | {us:.1f} | {reference / us:.1f}x |")

    n, iters = 30, args.iterations
    for dim in (10, 30):
        print(f"\n(b) Median best fitness over {args.seeds} seeds, {dim}-D, {n} x {iters} evals\n")
        print("| optimiser | " + " | ".join(FUNCTIONS) + " |\n|---|" + "---:|" * len(FUNCTIONS))
        for name, run in CONTENDERS.items():
            cells = []
            for fun, (lo, hi) in FUNCTIONS.values():
                best = [run(fun, dim, lo, hi, n, iters, seed) for seed in range(args.seeds)]
                cells.append(f"{np.median(best):.3g}")
            print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
