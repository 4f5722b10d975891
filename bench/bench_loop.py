"""Robot-steps per second of the full closed loop, fapf against ir-sim 2.12 in the same run.

fapf: five IR rays against 20 circular obstacles, modified APF, two PIDs, dynamic model,
one episode and a batch of 256 (target >= 1,000,000 robot-steps/s).  ir-sim: a headless world
with one diff-drive robot, a 5-beam lidar and 20 circular obstacles, its own 'dash' behaviour
(it has no APF).  Also the loop's own cost per period (`run_episode` with plugins that hand back
the same arrays every period: its bookkeeping and calls alone).  Prints Markdown.
Run: python bench/bench_loop.py
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from fapf_core.build import make
from fapf_core.episode import LoopSettings, run_episode
from fapf_core.interfaces import (
    Command,
    Context,
    Controller,
    Observation,
    Planner,
    Reference,
    Robot,
    RobotSpec,
    Truth,
)
from fapf_core.params import Params
from fapf_core.scenario import parse_scenario
from fapf_core.world import World

STEPS = 2000  # control periods per timed run (100 s of simulated time at dt = 0.05 s)


def scenario():
    rng = np.random.default_rng(0)
    centres = rng.uniform([2, -8], [38, 8], (20, 2))
    return parse_scenario(
        {
            "name": "bench",
            "bounds": [-5, -12, 45, 12],
            "time_limit": STEPS * 0.05,
            "start": {"pose": [0, 0, 0]},
            "goal": {"position": [40, 0]},
            "circles": [{"center": c.tolist(), "radius": 0.4} for c in centres],
        },
        "bench",
    )


def fapf_steps_per_second(batch: int, repeats: int = 3) -> float:
    sc = scenario()
    best = np.inf
    for _ in range(repeats):
        seeds = list(range(batch))
        robot, planner, controller = (
            make(kind, name, [{}] * batch, seed=seeds)
            for kind, name in (("robot", "sim"), ("planner", "mapf"), ("controller", "pid"))
        )
        # a goal at 40 m and 100 s: every episode runs all STEPS periods (or is still stepped)
        start = time.perf_counter()
        result = run_episode(
            sc, robot, planner, controller, LoopSettings(record=False, stall_time=1e9)
        )
        elapsed = time.perf_counter() - start
        steps = int(result.end_step.max())
        best = min(best, elapsed / (steps * batch))
    return 1.0 / best


class _Idle(Robot):
    """A robot that stands still and senses nothing, at no cost: the same arrays every period."""

    name, summary, Params = "idle", "stands still", Params

    def reset(self, scenario: Any, dt: float) -> Context:
        b, one = self.batch, np.ones(self.batch)
        rays = np.zeros((b, 5))
        self.obs = Observation(one, np.zeros((b, 3)), np.zeros((b, 2)), rays + 2, rays, one, one)
        self.state = Truth(np.zeros((b, 3)), np.zeros(b, bool), one)
        spec = RobotSpec(one, one, one, one, one / 10, "torque")
        return Context(World.from_scenario(scenario), spec, dt, b)

    def sense(self) -> Observation:
        return self.obs

    def act(self, command: Command) -> None:
        pass

    def truth(self) -> Truth:
        return self.state


class _Still(Planner):
    name, summary, Params = "still", "asks for nothing", Params

    def reset(self, ctx: Context) -> None:
        self.ref = Reference(np.zeros(self.batch), np.zeros(self.batch))

    def plan(self, obs: Observation) -> Reference:
        return self.ref


class _Zero(Controller):
    name, summary, Params = "zero", "commands nothing", Params

    def reset(self, ctx: Context) -> None:
        self.cmd = Command(np.zeros((self.batch, 2)))

    def control(self, ref: Reference, obs: Observation) -> Command:
        return self.cmd


def loop_cost_us(batch: int, record: bool, repeats: int = 3) -> float:
    """µs per period of run_episode around plugins that cost nothing (STEPS periods)."""
    best = np.inf
    for _ in range(repeats):
        robot, planner, controller = _Idle([{}] * batch), _Still([{}] * batch), _Zero([{}] * batch)
        settings = LoopSettings(record=record, stall_time=1e9)
        start = time.perf_counter()
        result = run_episode(scenario(), robot, planner, controller, settings)
        best = min(best, (time.perf_counter() - start) / int(result.end_step.max()))
    return best * 1e6


IRSIM_WORLD = """
world:
  height: 24
  width: 50
  step_time: 0.05
  sample_time: 0.05
  offset: [-5, -12]
  collision_mode: 'unobstructed'
robot:
  - kinematics: {name: 'diff'}
    shape: {name: 'circle', radius: 0.3}
    state: [0, 0, 0]
    goal: [40, 0, 0]
    vel_max: [0.5, 1.0]
    behavior: {name: 'dash'}
    sensors:
      - type: 'lidar2d'
        range_min: 0.0
        range_max: 2.0
        angle_range: 3.14159
        number: 5
obstacle:
  - number: 20
    distribution: {name: 'random', range_low: [2, -8, -3.14], range_high: [38, 8, 3.14]}
    shape: {name: 'circle', radius: 0.4}
"""


def irsim_steps_per_second(steps: int = 1000) -> float | None:
    try:
        import irsim
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as folder:
        world = Path(folder) / "bench.yaml"
        world.write_text(IRSIM_WORLD)
        env = irsim.make(str(world), headless=True, log_level="WARNING", seed=0)
        for _ in range(20):
            env.step()
        start = time.perf_counter()
        for _ in range(steps):
            env.step()
        elapsed = time.perf_counter() - start
        env.end(0)
    return steps / elapsed


def main() -> None:
    single = fapf_steps_per_second(1)
    batched = fapf_steps_per_second(256)
    peer = irsim_steps_per_second()
    print("| simulator (full loop, 5 IR rays, 20 obstacles) | robot-steps/s |")
    print("|---|---:|")
    print(f"| fapf, one episode (B = 1) | {single:,.0f} |")
    print(f"| fapf, batched (B = 256) | {batched:,.0f} |")
    print(f"| ir-sim 2.12, one robot | {peer:,.0f} |" if peer else "| ir-sim | not installed |")
    print("\n| the loop's own cost per period (plugins that cost nothing) | µs |\n|---|---:|")
    for batch in (1, 256):
        for record in (False, True):
            cost = loop_cost_us(batch, record)
            print(f"| B = {batch}, {'recording' if record else 'no'} trajectory | {cost:.1f} |")
    print(f"\nload average during the run: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
