"""The closed loop: termination reasons, metrics, tables, batch consistency."""

import numpy as np
import pandas as pd
import pytest
from fapf_testing import episode

from fapf_core.episode import REASONS
from fapf_core.scenario import parse_scenario


def field(time_limit=60.0, goal=(6.0, 0.0), goal_motion=None, **extra):
    target = {"position": list(goal), **({"motion": goal_motion} if goal_motion else {})}
    return parse_scenario(
        {
            "name": "field",
            "bounds": [-2, -4, 10, 4],
            "time_limit": time_limit,
            "start": {"pose": [0, 0, 0]},
            "goal": target,
            **extra,
        },
        "inline",
    )


#: a goal that runs out of the world at 0.45 m/s, ahead of the robot, which follows it out
ESCAPING = {"kind": "waypoints", "waypoints": [[8, 0], [14, 0]], "speed": 0.45, "mode": "once"}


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
        (field(goal=(8.0, 0.0), goal_motion=ESCAPING), {}, "out_of_bounds"),
        (
            field(walls=[{"start": [3, -3], "end": [3, 3], "thickness": 0.2}]),
            {"eta": 0.01, "d0": 0.1, "brake_fraction": 0.0},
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


def test_a_start_in_contact_warns_and_counts_as_one_collision():
    """A footprint that overlaps an obstacle at the start (a map too tight for the robot) is
    said, not hidden: a warning, reason collision, one contact, no turning per metre."""
    crowded = field(circles=[{"center": [0.4, 0.0], "radius": 0.2}])
    with pytest.warns(UserWarning, match="1 of 1 episodes start in contact"):
        m = episode(crowded).metrics
    assert m["reason"][0] == "collision" and m["collisions"][0] == 1
    assert np.isnan(m["turn_per_metre"][0])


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


def test_braking_limit_stops_a_heavy_robot_short_of_a_wall():
    """With a 50 kg load the robot decelerates 6x slower; planning the speed with it (and a
    velocity loop stiff enough for that mass) stops it short of a wall it would hit."""
    wall = field(walls=[{"start": [3, -3], "end": [3, 3], "thickness": 0.2}], time_limit=40.0)
    params = [{"eta": 0.01, "d0": 0.1, "brake_fraction": f} for f in (0.0, 0.5)]
    result = episode(
        wall,
        batch=2,
        robot_params={"payload_mass": 50.0},
        planner_params=params,
        controller_params={"kp_velocity": 30.0},
        record=True,
    )
    assert list(result.metrics["reason"]) == ["collision", "stall"]
    assert result.metrics["min_clearance"][1] > 0
    tr = result.trajectory
    a = 2 * 1.87 / (60.0 * 0.3)
    profile = np.sqrt(2 * 0.5 * a * np.maximum(tr["ir"][:, 1, 0] - 0.05, 0))
    assert np.all(tr["v_ref"][:, 1] <= profile + 1e-12)


def test_a_non_finite_reference_ends_the_episode_as_invalid_with_a_warning():
    """A NaN from a planner used to run on as a NaN pose and end as an 'ok' timeout."""
    from fapf_plugins.planners.apf import ModifiedAPF

    from fapf_core.build import make
    from fapf_core.episode import LoopSettings, run_episode
    from fapf_core.scenario import load_scenario

    class Broken(ModifiedAPF):
        name = "broken"

        def plan(self, obs):
            ref = super().plan(obs)
            if obs.t[0] >= 1.0:
                ref.v = np.where(np.arange(len(ref.v)) == 1, np.nan, ref.v)
            return ref

    seeds = [0, 1]
    with pytest.warns(UserWarning, match=r"1 of 2 episodes ended 'invalid': planner 'broken'"):
        result = run_episode(
            load_scenario("fig13a"),
            make("robot", "sim", [{}] * 2, seed=seeds),
            Broken([{}] * 2, seed=seeds),
            make("controller", "pid", [{}] * 2, seed=seeds),
            LoopSettings(max_time=5.0),
        )
    assert list(result.metrics["reason"]) == ["timeout", "invalid"]
    assert result.end_step[1] == 20  # the periods before the first NaN (t = 1 s) count
    assert np.isfinite(result.metrics["distance"]).all()
