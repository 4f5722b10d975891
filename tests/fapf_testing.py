"""Helpers for the test suite: run short episodes and the real `fapf` command."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from fapf_core.build import make
from fapf_core.episode import LoopSettings, run_episode
from fapf_core.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def episode(
    scenario,
    planner="mapf",
    controller="pid",
    robot="sim",
    *,
    batch=1,
    seed=0,
    planner_params=None,
    controller_params=None,
    robot_params=None,
    record=True,
):
    """Run `batch` episodes of a scenario (name or model) with the named plugins."""
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario

    def params(p):
        if isinstance(p, list):
            return p
        return [p or {}] * batch

    seeds = seed if isinstance(seed, list) else [seed] * batch
    return run_episode(
        sc,
        make("robot", robot, params(robot_params), seed=seeds),
        make("planner", planner, params(planner_params), seed=seeds),
        make("controller", controller, params(controller_params), seed=seeds),
        LoopSettings(record=record),
    )


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run the installed `fapf` command for real."""
    exe = Path(sys.executable).with_name("fapf")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [str(exe), *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=300
    )


def clearance(world, points, t=0.0):
    """Signed clearance (B,) of points (B, 2) in a World at time t: its scan without rays."""
    no_rays = np.empty((len(points), 0))
    return world.scan(np.asarray(points, float), no_rays, no_rays, t)[1]
