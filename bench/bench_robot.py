"""Time of the simulated robot's sense() and act() per control period, B = 1 and B = 256.

Worlds: the closed-loop benchmark's field (5 IR rays, 20 circles, bench_loop.py) and a BARN
field (a 30 x 30 occupancy grid, 9 rays with noise, the goldens' BARN robot; its grid ships
with the tests).  The robots follow a
speed and turn-rate reference through a small proportional law (not timed), so they keep
moving among the obstacles; their commands are recorded once and replayed while timing.
Prints Markdown.  Run: python bench/bench_robot.py
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
from bench_loop import scenario as bench_scenario

from fapf_core.build import make
from fapf_core.interfaces import Command

DT = 0.05
STEPS = 1000  # timed control periods per run
BARN_ROBOT = {
    "footprint_radius": 0.2,
    "v_max": 0.5,
    "ir_range": 1.5,
    "ir_noise_std": 0.02,
    "ir_angles": [k * 0.39269908169872414 for k in (0, -1, -2, -3, -4, 1, 2, 3, 4)],
}


def barn_scenario():
    os.environ.setdefault("FAPF_DATA", str(Path(__file__).parents[1] / "tests" / "data"))
    from fapf_core.study.sources import load_scenarios

    (sc,) = load_scenarios("barn:3")
    return sc


def commands(sc, params: dict, batch: int, v: float, turn: float) -> list[Command]:
    """The commands of a closed-loop run (not timed): replayed, they give the same run."""
    robot = make("robot", "sim", [params] * batch, seed=list(range(batch)))
    robot.reset(sc, DT)
    turn_rate = turn * np.linspace(0.6, 1.4, batch)
    out = []
    for k in range(STEPS):
        obs = robot.sense()
        forward = 5.0 * (v - obs.velocity[:, 0])
        steer = 2.0 * (turn_rate * np.cos(0.01 * k) - obs.velocity[:, 1])
        out.append(Command(np.column_stack((forward + steer, forward - steer))))
        robot.act(out[-1])
    return out


def time_robot(sc, params: dict, batch: int, v: float, turn: float) -> tuple[float, float]:
    """Best-of-three CPU microseconds per sense() and per act() call (CPU time, so that other
    processes on the machine count less)."""
    replay = commands(sc, params, batch, v, turn)
    best_loop = best_sense = np.inf
    for _ in range(3):
        robot = make("robot", "sim", [params] * batch, seed=list(range(batch)))
        robot.reset(sc, DT)
        start = time.process_time()
        for cmd in replay:
            robot.sense()
            robot.act(cmd)
        middle = time.process_time()
        for _ in replay:
            robot.sense()
        end = time.process_time()
        best_loop, best_sense = min(best_loop, middle - start), min(best_sense, end - middle)
    return 1e6 * best_sense / STEPS, 1e6 * (best_loop - best_sense) / STEPS


def main() -> None:
    worlds = [
        ("bench field (5 rays, 20 circles)", bench_scenario(), {}, 0.4, 0.2),
        ("BARN field 3 (9 noisy rays, 320 segments)", barn_scenario(), BARN_ROBOT, 0.3, 0.6),
    ]
    print("| world | B | sense, us | act, us | sense + act per robot, us |")
    print("|---|---:|---:|---:|---:|")
    for name, sc, params, v, turn in worlds:
        for batch in (1, 256):
            sense, act = time_robot(sc, params, batch, v, turn)
            per_robot = (sense + act) / batch
            print(f"| {name} | {batch} | {sense:.1f} | {act:.1f} | {per_robot:.2f} |")
    print(f"\nload average during the run: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
