"""Benchmark one 49-rule FLC (centroid) against scikit-fuzzy 0.5 on the same inputs.

Prints a Markdown table: batched (B = 4096; the partition path with shared MFs and with 64
parameter sets as a PSO swarm would give, the tables path and the grid path), one at a time
(B = 1 calls in a loop; the same paths, so an item gives bit-identically what it gives in any
batch), and scikit-fuzzy (scalar compute, and its array input), plus the largest difference
between ours and scikit-fuzzy and the time to build the FLC of 64 parameter sets with its
tables.
Run: .venv/bin/python bench/bench_fuzzy.py
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import skfuzzy as fuzz
from skfuzzy import control as ctrl

from fapf_core.fuzzy.pd import LABELS, centres_from_ratios, mac_vicar_whelan, pd_flc

RESOLUTION = 201
C = centres_from_ratios(1.0, 2 / 3, 0.5)


def _best(fn, repeat: int = 5) -> float:
    """Best wall time of `repeat` runs (s): the least disturbed by other load on the machine."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def _random_centres(rng: np.random.Generator, n: int) -> np.ndarray:
    c3, r2, r1 = rng.uniform([0.4, 0.2, 0.2], [1.0, 0.9, 0.9], (n, 3)).T
    return centres_from_ratios(c3, r2, r1)


def _skfuzzy() -> ctrl.ControlSystemSimulation:
    c1, c2, c3 = C[0]
    full = [-c3, -c2, -c1, 0.0, c1, c2, c3]
    ins = [ctrl.Antecedent(np.linspace(-1, 1, 2001), n) for n in ("e", "de")]
    out = ctrl.Consequent(np.linspace(-1, 1, RESOLUTION), "u", defuzzify_method="centroid")
    for var in ins:
        x = var.universe
        var["NB"], var["PB"] = fuzz.trapmf(x, [-1, -1, -c3, -c2]), fuzz.trapmf(x, [c2, c3, 1, 1])
        for k in range(1, 6):
            var[LABELS[k]] = fuzz.trimf(x, full[k - 1 : k + 2])
    mid = [(full[k] + full[k + 1]) / 2 for k in range(6)]
    slope = [8.0 / (full[k + 1] - full[k]) for k in range(6)]
    x = out.universe
    out["NB"], out["PB"] = fuzz.sigmf(x, mid[0], -slope[0]), fuzz.sigmf(x, mid[5], slope[5])
    for k in range(1, 6):
        out[LABELS[k]] = fuzz.dsigmf(x, mid[k - 1], slope[k - 1], mid[k], slope[k])
    base = mac_vicar_whelan()
    rules = [
        ctrl.Rule(ins[0][LABELS[i]] & ins[1][LABELS[j]], out[LABELS[c]])
        for (i, j), c in zip(base.antecedents.tolist(), base.consequents.tolist(), strict=True)
    ]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)


def main() -> None:
    warnings.simplefilter("ignore", DeprecationWarning)
    rng = np.random.default_rng(0)
    big = 4096
    e, de = rng.uniform(-1, 1, (2, big))
    flc = pd_flc(C, C, C, resolution=RESOLUTION)
    swarm = [_random_centres(rng, 64).repeat(big // 64, axis=0) for _ in range(3)]
    per_item = pd_flc(*swarm, resolution=RESOLUTION)
    flc(e, de)  # build the lazily made tables once
    build = _best(lambda: pd_flc(*swarm, resolution=RESOLUTION)(e, de), 1)
    per_item(e, de)
    flc(e, de, path="tables")
    rows = [
        ("fapf, batched B=4096, shared MFs (partition path)", _best(lambda: flc(e, de)) / big),
        (
            "fapf, batched B=4096, 64 parameter sets (partition path)",
            _best(lambda: per_item(e, de)) / big,
        ),
        (
            "fapf, batched B=4096, shared MFs (tables path)",
            _best(lambda: flc(e, de, path="tables")) / big,
        ),
        ("fapf, batched B=4096, grid path", _best(lambda: flc(e, de, path="general")) / big),
    ]
    one = [(np.array([a]), np.array([b])) for a, b in zip(e[:2000], de[:2000], strict=True)]
    rows.append(
        (
            "fapf, one at a time (B=1 calls, partition path)",
            _best(lambda: [flc(a, b) for a, b in one]) / 2000,
        )
    )
    rows.append(
        (
            "fapf, one at a time (B=1 calls, tables path)",
            _best(lambda: [flc(a, b, path="tables") for a, b in one], 3) / 2000,
        )
    )
    sim, n_sk = _skfuzzy(), 100

    def scalar_sk() -> list[float]:
        out = []
        for a, b in zip(e[:n_sk], de[:n_sk], strict=True):
            sim.input["e"], sim.input["de"] = a, b
            sim.compute()
            out.append(sim.output["u"])
        return out

    rows.append((f"scikit-fuzzy 0.5, one at a time ({n_sk} evals)", _best(scalar_sk, 1) / n_sk))
    sim.input["e"], sim.input["de"] = e[:1000], de[:1000]
    rows.append(("scikit-fuzzy 0.5, array input (1000)", _best(sim.compute, 1) / 1000))
    diff = np.abs(np.asarray(sim.output["u"]) - flc(e[:1000], de[:1000])).max()
    print("| evaluation of one 49-rule FLC (centroid) | µs / evaluation | evaluations / s |")
    print("|---|---:|---:|")
    for name, seconds in rows:
        print(f"| {name} | {seconds * 1e6:,.2f} | {1 / seconds:,.0f} |")
    print(f"\nmax |fapf - scikit-fuzzy| on 1000 inputs: {diff:.1e} (output range 2)")
    print(f"building the FLC with 64 parameter sets + first evaluation: {build * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
