"""Golden closed-loop trajectories: the reference every faster implementation must reproduce.

Each case is a shipped scenario run for a few hundred control periods by one built-in planner,
controller and robot model, two episodes with IR noise and distinct seeds.  The recorded file
(tests/data/golden/loop.npz) was written by the numpy implementation before the compiled
kernels replaced it; `python tests/golden_cases.py` rewrites it (only do that on purpose).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from fapf_core.build import make
from fapf_core.episode import LoopSettings, run_episode
from fapf_core.scenario import load_scenario
from fapf_core.study.sources import load_scenarios

FILE = Path(__file__).parent / "data" / "golden" / "loop.npz"
SCENARIOS = ("fig13a", "gnron", "maze", "moving_target", "static_moving", "ushape")
DATA = Path(__file__).parent / "data"  # BARN grids shipped with the tests
#: a BARN field (hundreds of grid cells) with the BARN study's robot and nine rays
BARN = {
    "footprint_radius": 0.2,
    "v_max": 0.5,
    "ir_range": 1.5,
    "ir_angles": [k * 0.39269908169872414 for k in (0, -1, -2, -3, -4, 1, 2, 3, 4)],
}
SEEDS = [3, 11]
STEPS = 300  # control periods of 0.05 s
#: (planner, planner params, controller, controller params, robot params)
SCHEMES = [
    ("apf", {}, "pid", {}, {}),
    ("mapf", {}, "pid", {}, {}),
    ("fapf", {}, "pid", {}, {}),
    ("fapf", {}, "fuzzy", {}, {}),
    ("mapf", {"knowledge": "map"}, "fuzzy", {}, {"payload_mass": 50.0}),
    ("fapf", {"aggregate": "nearest"}, "pid", {"output": "wheel_speed"}, {"model": "kinematic"}),
    ("fapf", {"d0": 0.6}, "fuzzy", {}, BARN),
    ("apf", {"d0": 0.6}, "pid", {}, BARN),
]
BARN_SCHEMES = (6, 7)
#: recorded per step: what the loop saw and decided; the metrics of the truncated episodes
KEYS = ("pose", "odom", "velocity", "v_ref", "theta_ref", "command", "ir", "clearance")
METRICS = ("time", "distance", "min_clearance", "collisions", "mse_velocity", "mse_azimuth")


def case_names() -> list[str]:
    shipped = [
        f"{sc}/{i}" for sc in SCENARIOS for i in range(len(SCHEMES)) if i not in BARN_SCHEMES
    ]
    return shipped + [f"barn:{k}/{i}" for k in (3, 7) for i in BARN_SCHEMES]


def _scenario(name: str):
    if not name.startswith("barn:"):
        return load_scenario(name)
    os.environ["FAPF_DATA"] = str(DATA)
    (scenario,) = load_scenarios(name)
    return scenario


def run_case(name: str, record: bool = True) -> dict[str, np.ndarray]:
    """The arrays of one case: trajectory (STEPS, B, ...) and metrics (B,); the metrics only
    without `record` (the loop's compiled path, where every plugin has one)."""
    scenario, index = name.split("/")
    planner, planner_params, controller, controller_params, robot_params = SCHEMES[int(index)]
    batch = len(SEEDS)
    robot_params = {"ir_noise_std": 0.02, **robot_params}
    result = run_episode(
        _scenario(scenario),
        make("robot", "sim", [robot_params] * batch, seed=SEEDS),
        make("planner", planner, [planner_params] * batch, seed=SEEDS),
        make("controller", controller, [controller_params] * batch, seed=SEEDS),
        LoopSettings(max_time=STEPS * 0.05, record=record),
    )
    out = {key: result.trajectory[key] for key in KEYS if record}
    out.update({f"metric_{key}": np.asarray(result.metrics[key], float) for key in METRICS})
    out["end_step"] = result.end_step.astype(float)
    return out


def record() -> None:
    """Rewrite the golden file from the current implementation."""
    FILE.parent.mkdir(parents=True, exist_ok=True)
    arrays = {
        f"{name}:{key}": value for name in case_names() for key, value in run_case(name).items()
    }
    np.savez_compressed(FILE, **arrays)
    print(f"wrote {len(case_names())} cases to {FILE}")


if __name__ == "__main__":
    sys.exit(record())
