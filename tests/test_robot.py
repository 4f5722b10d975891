"""Physics of the simulated robot against closed forms; sensors, encoders, odometry, collisions."""

import os
from pathlib import Path

import numpy as np
import pytest
from fapf_plugins.robots.sim import SimRobot, discretise

from fapf_core import noise
from fapf_core.interfaces import Command
from fapf_core.mathutil import rotate
from fapf_core.scenario import parse_scenario

DT = 0.05


def open_field(**extra):
    return parse_scenario(
        {
            "name": "open",
            "bounds": [-50, -50, 50, 50],
            "start": {"pose": [0, 0, 0]},
            "goal": {"position": [40, 0]},
            **extra,
        },
        "inline",
    )


def barn_fields(spec="barn:3"):
    os.environ.setdefault("FAPF_DATA", str(Path(__file__).parent / "data"))
    from fapf_core.study.sources import load_scenarios

    return load_scenarios(spec)


def drive(robot, values, kind, seconds, scenario=None):
    robot.reset(scenario or open_field(), DT)
    for _ in range(int(round(seconds / DT))):
        robot.act(Command(np.asarray(values, float), kind))
    return robot


def test_kinematic_straight_and_constant_turn_match_the_unicycle():
    r, b = 0.3, 0.25
    robot = drive(
        SimRobot([{"model": "kinematic"}] * 2), [[1.0, 1.0], [1.2, 0.6]], "wheel_speed", 10
    )
    assert robot.pose[0] == pytest.approx([r * 10.0, 0.0, 0.0], abs=1e-9)
    v, w = r * 0.9, r * 0.6 / (2 * b)
    t = 10.0
    expected = [v / w * np.sin(w * t), v / w * (1 - np.cos(w * t)), np.angle(np.exp(1j * w * t))]
    assert robot.pose[1] == pytest.approx(expected, abs=1e-9)


def test_dynamic_model_accelerates_as_the_closed_form():
    m, r, u, c = 10.0, 0.3, 0.5, 0.5
    robot = drive(SimRobot([{}, {"friction": c}]), [[u, u], [u, u]], "torque", 4.0)
    t = 4.0
    a = 2 * u / (m * r)
    assert robot.state[0, 0] == pytest.approx(a * t, rel=1e-9)
    assert robot.pose[0, 0] == pytest.approx(0.5 * a * t * t, rel=1e-9)
    rate = 2 * c / (m * r * r)
    assert robot.state[1, 0] == pytest.approx(u * r / c * (1 - np.exp(-rate * t)), rel=1e-9)


def test_dynamic_coasting_on_an_arc_matches_the_circle():
    robot = SimRobot()
    robot.reset(open_field(), DT)
    v, w = 0.4, 0.3
    robot.state[0] = [v, w, 0.0]
    for _ in range(200):
        robot.act(Command(np.zeros((1, 2)), "torque"))
    t = 200 * DT
    expected = [v / w * np.sin(w * t), v / w * (1 - np.cos(w * t))]
    assert robot.pose[0, :2] == pytest.approx(expected, abs=1e-9)


def test_torque_is_saturated_and_payload_accelerates_slower():
    robot = drive(SimRobot([{}, {"payload_mass": 50.0}]), [[5.0, 5.0], [5.0, 5.0]], "torque", 2.0)
    assert np.all(np.abs(robot.applied) <= 1.87 + 1e-12)
    v_empty, v_loaded = robot.state[:, 0]
    assert v_loaded < v_empty
    assert v_loaded / v_empty == pytest.approx(10.0 / 60.0, rel=1e-9)


def test_encoders_count_1000_pulses_per_3_revolutions():
    # kinematic wheels at 2*pi rad/s for 3 s: exactly 3 revolutions of each wheel
    robot = drive(
        SimRobot([{"model": "kinematic", "v_max": 5.0}]),
        [[2 * np.pi, 2 * np.pi]],
        "wheel_speed",
        3.0 + 1e-9,
    )
    assert robot.counts[0] == pytest.approx([1000, 1000], abs=1)


def test_odometry_without_noise_stays_close_and_a_radius_error_shows():
    values = [[1.1, 0.9]] * 2
    robot = drive(
        SimRobot([{"model": "kinematic"}, {"model": "kinematic", "odometry_scale": 1.03}]),
        values,
        "wheel_speed",
        30.0,
    )
    error = np.linalg.norm(robot.odom[:, :2] - robot.pose[:, :2], axis=1)
    assert error[0] < 0.03  # quantisation of 333 counts/rev only
    assert error[1] > 5 * error[0]
    obs = robot.sense()
    assert np.array_equal(obs.pose, robot.odom)


def test_ir_sensors_see_front_right_left_and_noise_is_seeded():
    sc = open_field(
        circles=[
            {"center": [3, 0], "radius": 0.5},
            {"center": [0, -2], "radius": 0.5},
            {"center": [0, 1.5], "radius": 0.5},
        ]
    )
    robot = SimRobot(
        [{"ir_range": 3.0}, {"ir_noise_std": 0.05}, {"ir_noise_std": 0.05}], seed=[0, 7, 7]
    )
    robot.reset(sc, DT)
    obs = robot.sense()
    assert obs.front[0] == pytest.approx(3 - 0.5 - 0.3)
    assert obs.right[0] == pytest.approx(2 - 0.5 - 0.3)
    assert obs.left[0] == pytest.approx(1.5 - 0.5 - 0.3)
    assert obs.ir[0, 1] == obs.ir_max[0]  # S2 at -45 degrees sees nothing
    assert np.array_equal(obs.ir[1], obs.ir[2])  # same seed, same noise
    assert not np.array_equal(obs.ir[0], obs.ir[1])
    other = SimRobot([{"ir_noise_std": 0.05}], seed=8)
    other.reset(sc, DT)
    assert not np.array_equal(other.sense().ir[0], obs.ir[1])


def test_collision_is_detected_on_contact():
    sc = open_field(walls=[{"start": [2, -2], "end": [2, 2], "thickness": 0.2}])
    robot = drive(SimRobot([{"model": "kinematic"}]), [[2.0, 2.0]], "wheel_speed", 4.0, sc)
    truth = robot.truth()
    assert robot.pose[0, 0] > 1.6 and truth.collided[0] and truth.clearance[0] < 0


def test_wrong_command_kind_or_shape_is_refused():
    robot = SimRobot()
    robot.reset(open_field(), DT)
    with pytest.raises(ValueError, match="needs torque commands"):
        robot.act(Command(np.zeros((1, 2)), "wheel_speed"))
    with pytest.raises(ValueError, match=r"command values must be \(1, 2\), got \(2, 2\)"):
        robot.act(Command(np.zeros((2, 2)), "torque"))


def test_observations_share_only_the_read_only_sensor_layout():
    robot = SimRobot([{}, {"ir_noise_std": 0.05}])
    robot.reset(open_field(circles=[{"center": [1.5, 0], "radius": 0.5}]), DT)
    first = robot.sense()
    robot.act(Command(np.ones((2, 2)), "torque"))
    second = robot.sense()
    assert second.ir_angles is first.ir_angles and not first.ir_angles.flags.writeable
    for key in ("t", "pose", "velocity", "ir", "goal"):
        a, b = getattr(first, key), getattr(second, key)
        assert not np.shares_memory(a, b) and b.flags.c_contiguous, key
    assert second.t.tolist() == [DT, DT] and second.goal.tolist() == [[40, 0], [40, 0]]


def test_ir_readings_are_the_full_scan_minus_footprint_plus_noise_clipped():
    (barn,) = barn_fields()
    params = [{"ir_noise_std": std, "ir_range": 1.0, "ir_min": 0.1} for std in (0.0, 0.05, 0.4)]
    robot = SimRobot(params * 30, seed=range(90))
    robot.reset(barn, DT)
    rng = np.random.default_rng(1)
    robot.pose[:] = rng.uniform([-4.5, 4.5, -np.pi], [0, 10, np.pi], (90, 3))  # in the field
    robot.state[:, 2] = robot.pose[:, 2]
    for _ in range(5):
        robot.act(Command(rng.uniform(-1, 2, (90, 2)), "torque"))
    obs, p = robot.sense(), robot.p
    cos, sin = rotate(np.cos(obs.ir_angles), np.sin(obs.ir_angles), robot.pose[:, 2])
    ranges = robot.world.scan(robot.pose[:, :2], cos, sin, robot.t)[0]
    keys = [np.uint64(noise.key(seed, robot.step)) for seed in robot.seeds]
    rays = range(cos.shape[1])
    gauss = np.array([[noise.gaussian(key, j, len(rays)) for j in rays] for key in keys])
    readings = ranges - p.footprint_radius[:, None] + p.ir_noise_std[:, None] * gauss
    expected = np.minimum(np.maximum(readings, p.ir_min[:, None]), p.ir_range[:, None])
    assert (obs.ir < p.ir_range[:, None]).mean() > 0.3  # walls are seen
    assert np.array_equal(obs.ir, expected)


def test_an_episode_does_not_depend_on_the_rest_of_its_batch():
    (barn,) = barn_fields()
    mixed = [
        {"ir_noise_std": 0.05, "payload_mass": 20.0},
        {"ir_noise_std": 0.02},
        {"preset": "rover5"},
    ]
    batch, alone = SimRobot(mixed, seed=[4, 5, 6]), SimRobot(mixed[1:2], seed=5)
    torques = np.random.default_rng(0).uniform(-1, 2, (60, 3, 2))
    for robot, rows in ((batch, slice(None)), (alone, slice(1, 2))):
        robot.reset(barn, DT)
        for u in torques:
            robot.act(Command(u[rows], "torque"))
    assert np.array_equal(batch.pose[1], alone.pose[0])
    assert np.array_equal(batch.sense().ir[1], alone.sense().ir[0])
    assert np.array_equal(batch.truth().clearance[1], alone.truth().clearance[0])


@pytest.mark.parametrize(
    ("angles", "message"),
    [
        ((0.0, 45.0), "ir_angles.1.*less than or equal to 3.14"),  # degrees by mistake
        ((), "ir_angles.*at least 1 item"),
    ],
)
def test_sensor_directions_must_be_radians_within_a_half_turn(angles, message):
    from fapf_core.errors import ConfigError

    with pytest.raises(ConfigError, match=message):
        SimRobot([{"ir_angles": angles}])


def expm_discretisation(p, dt):
    """The reference: Ad, Bd from scipy's matrix exponential of the augmented continuous model."""
    from scipy.linalg import expm

    mass = p.mass + p.payload_mass
    inertia = p.inertia + p.payload_mass * p.payload_radius**2
    r, b, c, iw = p.wheel_radius, p.half_track, p.friction, p.wheel_inertia
    mv, mw = mass * r**2 + 2 * iw, inertia * r**2 + 2 * b**2 * iw
    ad, bd = [], []
    for k in range(len(mass)):
        m = np.zeros((5, 5))
        m[0, 0], m[1, 1], m[2, 1] = -2 * c[k] / mv[k], -2 * c[k] * b[k] ** 2 / mw[k], 1.0
        m[0, 3:] = r[k] / mv[k]
        m[1, 3:] = np.array([1, -1]) * r[k] * b[k] / mw[k]
        e = expm(m * dt)
        ad.append(e[:3, :3])
        bd.append(e[:3, 3:])
    return np.array(ad), np.array(bd)


@pytest.mark.parametrize("dt", [0.001, 0.05, 0.5])
def test_closed_form_discretisation_equals_the_matrix_exponential(dt):
    rng = np.random.default_rng(3)
    params = [{}, {"preset": "rover5"}, {"payload_mass": 50.0}]
    params += [
        {
            "friction": f,
            "wheel_inertia": float(rng.uniform(0, 0.05)),
            "mass": float(rng.uniform(1, 50)),
            "inertia": float(rng.uniform(0.01, 5)),
        }
        for f in (1e-9, 1e-4, 0.01, 0.3, 2.0, 10.0)
    ]
    robot = SimRobot(params)
    ad, bd = discretise(robot.p, dt)
    ad_ref, bd_ref = expm_discretisation(robot.p, dt)
    np.testing.assert_allclose(ad, ad_ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(bd, bd_ref, rtol=1e-12, atol=1e-15)
