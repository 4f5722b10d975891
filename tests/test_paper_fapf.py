"""The paper's claims for its own schemes: FAPF-PID and FAPF-FC reach the goal, no collision,
in every scenario of the paper, with IR noise on, over 10 seeds each (one batched rollout)."""

import pytest
from fapf_testing import episode

SCENARIOS = ["fig13a", "gnron", "ushape", "static_moving", "moving_target", "maze"]
SEEDS = list(range(10))
NOISY = {"ir_noise_std": 0.02}


@pytest.mark.parametrize("controller", ["pid", "fuzzy"])
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_fapf_reaches_every_paper_scenario_without_collision(scenario, controller):
    result = episode(
        scenario, "fapf", controller, batch=10, seed=SEEDS, robot_params=NOISY, record=False
    )
    reasons = list(result.metrics["reason"])
    assert reasons == ["goal"] * 10, reasons
    assert not result.metrics["collisions"].any()


def test_the_sensor_groups_follow_the_ray_directions_not_their_order():
    """front / right / left (the fuzzy layer's inputs) are found by direction: the default five
    rays listed in another order give the same episode; seven rays group as expected."""
    import numpy as np

    from fapf_core.interfaces import Observation, ray_groups

    shuffled = [np.pi / 2, -np.pi / 4, 0.0, np.pi / 4, -np.pi / 2]  # S5, S2, S1, S4, S3
    runs = [
        episode("ushape", "fapf", "fuzzy", robot_params=r) for r in ({}, {"ir_angles": shuffled})
    ]
    for key in ("reason", "time", "distance", "min_clearance"):
        assert runs[0].metrics[key] == runs[1].metrics[key], key

    seven = np.radians([[0, 30, -30, 60, -60, 90, 150]])
    ir = np.array([[1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.1]])
    obs = Observation(
        np.zeros(1), np.zeros((1, 3)), np.zeros((1, 2)), ir, seven, np.ones(1), np.ones((1, 2))
    )
    assert (obs.front[0], obs.right[0], obs.left[0]) == (1.0, 0.6, 0.5)  # the rear ray is neither

    nine = np.radians([[0, -22.5, -45, -67.5, -90, 22.5, 45, 67.5, 90]])
    exact, rounded = ray_groups(nine), ray_groups(nine.round(4))  # as a study file may give them
    assert np.array_equal(exact, rounded)
    assert exact[0].sum() == 1 and exact[1].sum() == exact[2].sum() == 4  # S1 alone looks ahead
    assert exact[3].sum() == 5  # braking reads the rays within 45 degrees: 0, 22.5, 45 each side


@pytest.mark.parametrize("offset", [-0.2, 0.2])
def test_a_small_obstacle_between_two_of_five_rays_is_hit_and_nine_rays_avoid_it(offset):
    """The BARN collisions (README): a 0.15 m cell 0.2 m off the path lies in the 45 degree gap
    of the paper's five rays and is seen too late; rays every 22.5 degrees see it in time."""
    import numpy as np

    from fapf_core.scenario import parse_scenario

    cell = parse_scenario(
        {
            "name": "cell",
            "description": "test: one small cell beside a straight run",
            "bounds": [-1, -3, 8, 3],
            "time_limit": 30.0,
            "start": {"pose": [0, 0, 0]},
            "goal": {"position": [6, 0], "tolerance": 0.3},
            "circles": [{"center": [3.0, offset], "radius": 0.075}],
        },
        "test",
    )
    barn_robot = {"footprint_radius": 0.2, "v_max": 0.5, "ir_range": 1.5}  # studies/barn.toml's
    nine = list(np.radians([0, -22.5, -45, -67.5, -90, 22.5, 45, 67.5, 90]))
    ends = [
        episode(cell, "fapf", "pid", robot_params=robot, planner_params={"d0": 0.6}).metrics
        for robot in (barn_robot, {**barn_robot, "ir_angles": nine})
    ]
    assert [m["reason"][0] for m in ends] == ["collision", "goal"]
    assert ends[1]["min_clearance"][0] > 0.02
