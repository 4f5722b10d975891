"""The closed loop: termination reasons, metrics, tables, batch consistency."""

import numpy as np
import pandas as pd
import pytest
from fapf_testing import episode

from fapf_core.episode import REASONS
from fapf_core.scenario import parse_scenario


def field(time_limit=60.0, goal=(6.0, 0.0), **extra):
    return parse_scenario(
        {
            "name": "field",
            "bounds": [-2, -4, 10, 4],
            "time_limit": time_limit,
            "start": {"pose": [0, 0, 0]},
            "goal": {"position": list(goal)},
            **extra,
        },
        "inline",
    )


def test_open_field_reaches_goal_on_a_straight_line():
    result = episode(field())
    m = result.metrics
    assert m["reason"][0] == "goal" and m["success"][0]
    assert m["path_ratio"][0] == pytest.approx(1.0, abs=0.03)
    assert m["distance"][0] == pytest.approx(6.0 - 0.15, abs=0.1)
    assert m["time"][0] > (6.0 - 0.15) / 0.5  # no faster than v_max
    assert m["odometry_error"][0] < 0.02


@pytest.mark.parametrize(
    ("scenario", "planner_params", "reason"),
    [
        (field(time_limit=3.0), {}, "timeout"),
        (field(goal=(14.0, 0.0)), {}, "out_of_bounds"),
        (
            field(walls=[{"start": [3, -3], "end": [3, 3], "thickness": 0.2}]),
            {"eta": 0.01, "d0": 0.1},
            "collision",
        ),
        ("fig13a", {}, "stall"),
    ],
)
def test_each_termination_reason(scenario, planner_params, reason):
    result = episode(scenario, planner_params=planner_params, record=False)
    assert result.metrics["reason"][0] == reason
    assert reason in REASONS
    assert (result.metrics["collisions"][0] > 0) == (reason == "collision")


def test_trajectory_table_is_tidy_and_ends_with_each_episode():
    result = episode(field(), batch=2, controller_params=[{}, {"kp_velocity": 1.0}])
    traj = result.trajectory_frame()
    assert isinstance(traj, pd.DataFrame)
    counts = traj.groupby("episode").size().to_numpy()
    assert np.array_equal(counts, result.end_step)
    for column in (
        "t",
        "x",
        "y",
        "theta",
        "x_odom",
        "v_ref",
        "theta_ref",
        "u_right",
        "u_left",
        "ir_0",
        "ir_4",
        "goal_x",
        "clearance",
    ):
        assert column in traj.columns
    assert result.end_step[0] != result.end_step[1]  # different gains, different episodes
    metrics = result.metrics_frame()
    assert len(metrics) == 2 and {"success", "mse", "turn_per_metre"} <= set(metrics.columns)


def test_commands_stay_within_torque_saturation_in_a_real_episode():
    result = episode("ushape", record=True)
    assert np.abs(result.trajectory["command"]).max() <= 1.87 + 1e-12


def test_heavier_payload_takes_longer_to_reach_the_goal():
    result = episode(field(), batch=2, robot_params=[{}, {"payload_mass": 50.0}], record=False)
    assert result.metrics["success"].all()
    assert result.metrics["time"][1] > result.metrics["time"][0]
