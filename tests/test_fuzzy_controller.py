"""FuzzyController plugin: shapes, saturation, signs, the 24 tunable parameters, validation."""

from __future__ import annotations

import numpy as np
import pytest
from fapf_plugins.controllers import fapf_controllers
from fapf_plugins.controllers.fuzzy import FuzzyController

from fapf_core.build import make
from fapf_core.episode import LoopSettings, run_episode
from fapf_core.errors import ConfigError
from fapf_core.interfaces import Context, Observation, Reference, RobotSpec
from fapf_core.params import tunable_specs
from fapf_core.scenario import parse_scenario

TAU = 1.87


def _context(b: int) -> Context:
    full = np.full
    spec = RobotSpec(
        full(b, TAU), full(b, 1.0), full(b, 0.3), full(b, 0.25), full(b, 0.3), "torque"
    )
    return Context(None, spec, 0.05, b)


def _obs(v: np.ndarray, theta: np.ndarray) -> Observation:
    b = len(v)
    pose = np.stack((np.zeros(b), np.zeros(b), theta), axis=1)
    vel = np.stack((v, np.zeros(b)), axis=1)
    z = np.zeros((b, 5))
    return Observation(np.zeros(b), pose, vel, z, z, np.ones(b), np.zeros((b, 2)))


def _step(ctrl: FuzzyController, v_ref, theta_ref, v, theta) -> np.ndarray:
    ref = Reference(np.asarray(v_ref, float), np.asarray(theta_ref, float))
    return ctrl.control(ref, _obs(np.asarray(v, float), np.asarray(theta, float))).values


def test_registered_and_24_tunable_parameters():
    assert FuzzyController in fapf_controllers()
    specs = tunable_specs(FuzzyController.Params)
    assert len(specs) == 24
    for role in ("velocity", "azimuth"):
        names = {s.name for s in specs if s.name.startswith(role)}
        assert len(names) == 12 and {f"{role}_k_e", f"{role}_k_de", f"{role}_k_u"} <= names
    assert all(s.lo is not None and s.hi is not None and s.lo < s.hi for s in specs)


def test_out_of_range_parameter_refused():
    with pytest.raises(ConfigError, match="azimuth_e_r2"):
        FuzzyController({"azimuth_e_r2": 1.5})
    with pytest.raises(ConfigError, match="unknown parameter"):
        FuzzyController({"velocity_k_p": 1.0})


def test_shapes_signs_and_saturation():
    b = 4
    ctrl = FuzzyController([{}] * b)
    ctrl.reset(_context(b))
    zero = np.zeros(b)
    u = _step(ctrl, [0.5, -0.5, 0.0, 0.0], [0.0, 0.0, 0.5, -0.5], zero, zero)
    assert u.shape == (b, 2)
    assert (u[0] > 0).all() and (u[1] < 0).all()  # faster / slower: both wheels
    assert u[2, 0] > u[2, 1] and u[3, 0] < u[3, 1]  # CCW / CW: right wheel more / less
    big = _step(ctrl, [50.0, -50.0, 50.0, 0.0], [3.0, -3.0, -3.0, 3.0], zero, zero)
    assert np.abs(big).max() <= TAU + 1e-12
    assert np.isclose(np.abs(big).max(), TAU)
    ctrl.reset(_context(b))  # else the jump from the last step is a large change of error
    still = _step(ctrl, zero, zero, zero, zero)
    assert np.abs(still).max() < 1e-9  # zero error and zero change give zero torque


def test_per_item_parameters_match_single_runs():
    sets = [
        {},
        {"velocity_k_e": 5.0, "velocity_u_r2": 0.4},
        {"azimuth_k_u": 0.5, "azimuth_e_c3": 0.6},
    ]
    v_ref, th_ref = np.array([0.4, 0.4, 0.1]), np.array([0.3, 0.3, -0.8])
    v, th = np.array([0.1, 0.1, 0.0]), np.array([0.0, 0.0, 0.2])
    batch = FuzzyController(sets)
    batch.reset(_context(3))
    together = [
        _step(batch, v_ref, th_ref, v, th),
        _step(batch, v_ref, th_ref, v + 0.05, th + 0.02),
    ]
    for i, params in enumerate(sets):
        one = FuzzyController(params)
        one.reset(_context(1))
        sl = slice(i, i + 1)
        first = _step(one, v_ref[sl], th_ref[sl], v[sl], th[sl])
        second = _step(one, v_ref[sl], th_ref[sl], v[sl] + 0.05, th[sl] + 0.02)
        assert np.array_equal(first, together[0][sl])
        assert np.array_equal(second, together[1][sl])
    assert not np.allclose(together[0][0], together[0][1])


def test_a_swarm_of_parameter_sets_builds_its_tables_as_it_runs():
    """Many parameter sets (as a PSO swarm batches them): their FLC tables are made lazily,
    mid-step, and each episode's commands are still exactly those it gives alone."""
    rng = np.random.default_rng(9)
    names = ("velocity_e_r2", "velocity_u_c3", "azimuth_de_r1", "azimuth_u_r2")
    sets = [{n: float(rng.uniform(0.45, 0.85)) for n in names} for _ in range(8)]
    b = len(sets)
    swarm = FuzzyController(sets)
    swarm.reset(_context(b))
    assert swarm.flc.partition is not None and swarm.flc.partition.packed[4].shape[1] == 0
    v_ref, th_ref, v, th = rng.uniform(-0.5, 0.5, (4, 3, b))
    together = [_step(swarm, v_ref[k], th_ref[k], v[k], th[k]) for k in range(3)]
    for i, params in enumerate(sets):
        one = FuzzyController(params)
        one.reset(_context(1))
        for k in range(3):
            sl = slice(i, i + 1)
            assert np.array_equal(
                _step(one, v_ref[k, sl], th_ref[k, sl], v[k, sl], th[k, sl]), together[k][sl]
            )


MIXED = [
    {},
    {"velocity_k_e": 5.0, "velocity_u_r2": 0.4, "azimuth_e_c3": 0.6},
    {},
    {"azimuth_k_u": 1.0, "azimuth_de_r1": 0.3, "velocity_e_r1": 0.7},
]
PAST_ONE_OBSTACLE = {
    "name": "batch invariance",
    "bounds": [-2.0, -3.0, 8.0, 3.0],
    "time_limit": 4.0,
    "start": {"pose": [0.0, 0.0, 0.0]},
    "goal": {"position": [6.0, 0.2]},
    "circles": [{"center": [2.5, 0.3], "radius": 0.4}],
}


def _episode(params: list[dict], seeds: list[int]):
    b = len(params)
    robot = make("robot", "sim", [{"ir_noise_std": 0.01}] * b, seed=seeds)
    planner = make("planner", "mapf", [{}] * b)
    ctrl = make("controller", "fuzzy", params)
    scenario = parse_scenario(PAST_ONE_OBSTACLE, "test scenario")
    return run_episode(scenario, robot, planner, ctrl, LoopSettings(record=True))


def test_each_item_of_a_mixed_batch_gives_exactly_its_commands_alone():
    """Batch invariance over a closed-loop episode (noisy IR, per-item seeds and parameters)."""
    together = _episode(MIXED, [0, 1, 2, 3])
    commands = together.trajectory["command"]
    assert not np.array_equal(commands[:, 0], commands[:, 1])  # the parameters matter
    for i, params in enumerate(MIXED):
        alone = _episode([params], [i])
        end = int(together.end_step[i])
        assert end > 20 and alone.end_step[0] == end
        assert np.array_equal(alone.trajectory["command"][:end, 0], commands[:end, i])


def _closed_loop(v_ref: float, theta_ref: float, seconds: float = 8.0) -> np.ndarray:
    """Deng preset, simple torque dynamics: M v' = (u_r + u_l)/r, J w' = b (u_r - u_l)/r."""
    ctrl = FuzzyController()
    ctrl.reset(_context(1))
    v = w = th = 0.0
    for _ in range(int(seconds / 0.05)):
        u = _step(ctrl, [v_ref], [theta_ref], [v], [th])[0]
        v += 0.05 * (u[0] + u[1]) / (0.3 * 10.0)
        w += 0.05 * 0.25 * (u[0] - u[1]) / (0.3 * 1.0)
        th += 0.05 * w
    return np.array([v, th])


def test_defaults_track_speed_and_heading_steps():
    assert np.allclose(_closed_loop(0.8, 1.0), [0.8, 1.0], atol=0.02)
    assert np.allclose(_closed_loop(0.3, -2.5), [0.3, -2.5], atol=0.02)


def test_each_flc_takes_its_own_membership_shapes():
    """The velocity FLC's centres come from the velocity parameters, not the azimuth ones."""
    controller = FuzzyController([{"velocity_u_c3": 0.5, "azimuth_u_c3": 1.0}])
    velocity, azimuth = controller.build("velocity"), controller.build("azimuth")
    peak = {name: var.output.terms["PB"] for name, var in (("v", velocity), ("a", azimuth))}
    assert not np.array_equal(peak["v"].params, peak["a"].params)
    both = controller.flc.output.terms["PB"].params
    assert np.array_equal(both[:1], peak["v"].params) and np.array_equal(both[1:], peak["a"].params)
