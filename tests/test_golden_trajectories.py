"""The closed loop reproduces the golden trajectories recorded before the compiled kernels.

Every shipped scenario and two BARN fields, each built-in planner and controller, both robot
models, IR noise, two seeds: a few hundred periods must match to 1e-9 (the loop is chaotic, so
a change of arithmetic order shows within these steps), and so must the metrics.
"""

import numpy as np
import pytest
from golden_cases import FILE, case_names, run_case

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
