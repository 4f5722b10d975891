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
