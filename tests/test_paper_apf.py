"""What the foundation reproduces of the paper (Fig. 13): classical APF-PID gets stuck.

Each case runs one noise-free episode and five with 2 cm IR noise, batched.
"""

import numpy as np
import pytest
from fapf_testing import episode

NOISE = [{}] + [{"ir_noise_std": 0.02}] * 5
SEEDS = list(range(6))


@pytest.mark.parametrize("scenario", ["fig13a", "gnron", "ushape"])
def test_classical_apf_pid_stalls_without_collision(scenario):
    result = episode(scenario, "apf", batch=6, seed=SEEDS, robot_params=NOISE, record=False)
    assert list(result.metrics["reason"]) == ["stall"] * 6
    assert not result.metrics["collisions"].any()
    assert np.all(result.metrics["min_clearance"] > 0)


def test_modified_apf_reaches_the_goal_in_gnron_where_classical_cannot():
    """The goal factor d_g^n makes the goal the global minimum (map knowledge of the obstacle)."""
    modified = episode(
        "gnron",
        "mapf",
        batch=6,
        seed=SEEDS,
        robot_params=NOISE,
        planner_params={"knowledge": "map"},
        record=False,
    )
    classical = episode(
        "gnron",
        "apf",
        batch=6,
        seed=SEEDS,
        robot_params=NOISE,
        planner_params={"knowledge": "map"},
        record=False,
    )
    assert modified.metrics["success"].all() and not modified.metrics["collisions"].any()
    assert not classical.metrics["success"].any()


def test_gnron_with_five_ir_rays_the_offset_is_invisible():
    """Physics, recorded: the obstacle is 2.4 cm off the line; the front ray alone sees it and
    pushes straight back, so even the modified APF stalls on the saddle from sensors alone."""
    result = episode("gnron", "mapf", batch=6, seed=SEEDS, robot_params=NOISE, record=False)
    assert list(result.metrics["reason"]) == ["stall"] * 6
    assert not result.metrics["collisions"].any()


def test_fig13a_saddle_of_the_modified_apf_is_recorded():
    """Obstacle exactly on the line: a saddle of both potentials.  From the IR rays the modified
    APF stalls in front of it with and without noise, never touching it; with map knowledge the
    saddle is unstable and the robot slides round."""
    sensed = episode("fig13a", "mapf", batch=6, seed=SEEDS, robot_params=NOISE, record=False)
    mapped = episode("fig13a", "mapf", planner_params={"knowledge": "map"}, record=False)
    assert list(sensed.metrics["reason"]) == ["stall"] * 6
    assert sensed.metrics["min_clearance"].min() > 0.2
    assert mapped.metrics["reason"][0] == "goal" and mapped.metrics["collisions"][0] == 0
