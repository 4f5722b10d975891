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
