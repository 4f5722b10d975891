"""The closed loop reproduces the golden trajectories recorded before the compiled kernels.

Every shipped scenario and two BARN fields, each built-in planner and controller, both robot
models, IR noise, two seeds: a few hundred periods must match to 1e-9 (the loop is chaotic, so
a change of arithmetic order shows within these steps), and so must the metrics, in the Python
loop (which records) and in the compiled one (fapf_core.fused, which runs when nothing is
recorded and every plugin has kernels: all but the map-knowledge planner here).
"""

import numpy as np
import pytest
from golden_cases import FILE, SCHEMES, SEEDS, case_names, run_case

from fapf_core.build import make
from fapf_core.scenario import load_scenario

TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def golden():
    with np.load(FILE) as data:
        return {key: data[key] for key in data.files}


@pytest.mark.parametrize("name", case_names())
def test_the_loop_reproduces_the_golden_trajectory(golden, name):
    for key, value in run_case(name).items():
        expected = golden[f"{name}:{key}"]
        assert value.shape == expected.shape, key
        np.testing.assert_allclose(value, expected, rtol=0, atol=TOLERANCE, err_msg=key)


@pytest.mark.parametrize("name", case_names())
def test_the_compiled_loop_gives_the_golden_metrics(golden, name):
    for key, value in run_case(name, record=False).items():
        expected = golden[f"{name}:{key}"]
        np.testing.assert_allclose(value, expected, rtol=0, atol=TOLERANCE, err_msg=key)


@pytest.mark.parametrize("scheme", SCHEMES, ids=lambda s: f"{s[0]}-{s[2]}")
def test_the_built_in_plugins_run_in_the_compiled_loop(scheme):
    """Every built-in planner and controller has kernels for its period, so the loop above is
    the compiled one; the planner with the map's knowledge queries the map in Python."""
    planner, planner_params, controller, controller_params, robot_params = scheme
    robot = make("robot", "sim", [robot_params] * 2, seed=SEEDS)
    plugins = (
        robot,
        make("planner", planner, [planner_params] * 2),
        make("controller", controller, [controller_params] * 2),
    )
    ctx = robot.reset(load_scenario("ushape"), 0.05)
    for plugin in plugins[1:]:
        plugin.reset(ctx)
    obs = robot.sense()
    assert robot.compiled() is not None and plugins[2].compiled(obs) is not None
    assert (plugins[1].compiled(obs) is None) == (planner_params.get("knowledge") == "map")
