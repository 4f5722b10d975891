"""Golden vectors: the firmware's FAPF-FC (host build of firmware/fapf) against the Python plugins.

Inputs are generated here, the Python implementation gives the expected outputs, and the C code
must agree within 1 % of each output's range (the FLC's documented approximation, flc.h; the
fuzzy layers' fixed point, q16.h; the rest is float32 arithmetic).  Inputs are given at the
board's resolution (IR readings in whole mm, FLC inputs Q15, avoidance inputs Q16) to both sides.
Measured worst cases are printed with -s.
"""

from __future__ import annotations

import ctypes as C

import numpy as np
import pytest
from fapf_plugins.controllers.fuzzy import FuzzyController
from fapf_plugins.planners.apf import ModifiedAPF
from fapf_plugins.planners.avoidance import Avoidance
from fapf_plugins.planners.fapf import FAPF
from fw_host import ApfObs, ApfOut, FapfOut, FlcShape

from fapf_core.fuzzy.pd import centres_from_ratios, pd_flc
from fapf_core.interfaces import Context, Observation, RobotSpec
from fapf_core.mathutil import wrap

DT = 0.05
IR_ANGLES = np.array([0.0, -np.pi / 4, -np.pi / 2, np.pi / 4, np.pi / 2])
IR_MAX = 0.8
IR_MAX_MM, IR_MIN_MM = 800, 100
TAU_MAX, V_MAX = 1.87, 0.5  # the "deng" body
ACCEL_MAX = 2 * TAU_MAX * 0.3 / (10.0 * 0.3**2)  # its full-torque deceleration (sim.accel_max)
ROBOT = {"tau_max_nm": TAU_MAX, "v_max_mps": V_MAX}


def context(accel_max: float | None = None) -> Context:
    tau, v, r, b, radius = (np.array([x]) for x in (TAU_MAX, V_MAX, 0.3, 0.25, 0.3))
    accel = None if accel_max is None else np.array([accel_max])
    spec = RobotSpec(tau, v, r, b, radius, "torque", accel)
    return Context(world=None, spec=spec, dt=DT, batch=1)


def observation(pose, ir_mm, goal, velocity=(0.0, 0.0)) -> Observation:
    return Observation(
        np.array([0.0]),
        np.array([pose], float),
        np.array([velocity], float),
        np.array([ir_mm], float) / 1000.0,
        IR_ANGLES[None].copy(),
        np.array([IR_MAX]),
        np.array([goal], float),
    )


def c_obs(pose, ir_mm, goal) -> ApfObs:
    x, y, theta = pose
    return ApfObs(x, y, theta, np.cos(theta), np.sin(theta), (C.c_uint16 * 5)(*ir_mm), *goal)


def q15(x: np.ndarray) -> np.ndarray:
    """FLC inputs as the board holds them: Q15, -1 .. 1 as -32767 .. 32767."""
    return np.round(np.clip(x, -1, 1) * 32767).astype(int)


def q16(x: np.ndarray) -> np.ndarray:
    """Normalised distances as the board holds them: Q16, 0 .. 1 as 0 .. 65535."""
    return np.round(np.clip(x, 0, 1) * 65535).astype(int)


def random_tuning(rng) -> dict[str, float]:
    """A random tunable set of the fuzzy controller within bounds: gains per FLC, label shapes
    shared by both FLCs.  Shared because FuzzyController._centres (plugins/controllers/fuzzy.py)
    builds both FLCs from the azimuth shapes (a late-bound loop variable); the C code takes each
    FLC's own, which test_flc_agrees_with_the_python_fuzzy_pd checks shape set by shape set."""
    values: dict[str, float] = {}
    for var in ("e", "de", "u"):
        shape = {
            "c3": rng.uniform(0.4, 1.0),
            "r2": rng.uniform(0.2, 0.9),
            "r1": rng.uniform(0.2, 0.9),
        }
        values |= {
            f"{role}_{var}_{k}": x for role in ("velocity", "azimuth") for k, x in shape.items()
        }
    for role in ("velocity", "azimuth"):
        values |= {
            f"{role}_k_e": rng.uniform(0.5, 10),
            f"{role}_k_de": rng.uniform(0, 3),
            f"{role}_k_u": rng.uniform(0.5, 5),
        }
    return values


@pytest.mark.parametrize("seed", [None, 1, 2, 3])
def test_flc_agrees_with_the_python_fuzzy_pd(fw, seed):
    rng = np.random.default_rng(seed)
    if seed is None:  # the plugin's defaults
        shapes = [(1.0, 2 / 3, 0.5)] * 3
    else:
        shapes = [
            (rng.uniform(0.4, 1), rng.uniform(0.2, 0.9), rng.uniform(0.2, 0.9)) for _ in range(3)
        ]
    flc = C.create_string_buffer(fw.lib.host_flc_size())
    fw.lib.flc_build(flc, *(FlcShape(*s) for s in shapes), 4.0)
    python = pd_flc(*(centres_from_ratios(*s) for s in shapes))
    e, de = rng.uniform(-1, 1, (2, 3000))
    e[:8], de[:8] = [-1, 1, 0, 0, -1, 1, 0.5, -0.25], [0, 0, -1, 1, -1, 1, 0.5, 0.25]
    e, de = q15(e), q15(de)
    expected = python(e / 32767, de / 32767)
    got = np.array(
        [fw.lib.flc_eval(flc, a, b) for a, b in zip(e.tolist(), de.tolist(), strict=True)]
    )
    worst = np.abs(got - expected).max()
    print(f"FLC shapes {seed}: worst |C - Python| = {worst:.5f} of the range 2")
    assert worst <= 0.01 * 2


def test_avoidance_systems_agree_with_the_python_layer(fw):
    rng = np.random.default_rng(4)
    front, side = q16(rng.uniform(-0.05, 1.05, (2, 4000)))  # a little beyond [0, 1]: clipped
    avoid = Avoidance()
    turn, speed = avoid.follow(front / 65535, side / 65535)
    for name, expected, span in (
        ("avoid_risk", avoid.risk(front / 65535, side / 65535), 1.0),
        ("avoid_turn", turn, np.pi / 2 + np.pi / 8),
        ("avoid_speed", speed, 1.0),
    ):
        fn = getattr(fw.lib, name)
        got = np.array([fn(a, b) for a, b in zip(front.tolist(), side.tolist(), strict=True)])
        worst = np.abs(got - expected).max()
        print(f"{name}: worst |C - Python| = {worst:.2e} of the range {span:.3f}")
        assert worst <= 0.01 * span


def random_ir(rng, n, unseen=1 / 3):
    """IR readings (n, 5) in mm: 100..800, a share `unseen` of them seeing nothing (800)."""
    ir = rng.integers(IR_MIN_MM, IR_MAX_MM, (n, 5), endpoint=True)
    ir[rng.random((n, 5)) < unseen] = IR_MAX_MM
    return ir


def apf_config(fw, params) -> C.Array:
    config = C.create_string_buffer(fw.lib.host_apf_config_size())
    fw.lib.apf_configure(config, params)
    return config


@pytest.mark.parametrize("braking", [False, True])
def test_apf_force_and_reference_agree_for_random_readings_and_goals(fw, braking):
    """With braking, the body's deceleration is known and the speed limited to what can stop
    short of the forward readings; brake_fraction and stop_distance vary, and fewer obstacles
    are seen (among many the APF mostly points away, speed 0)."""
    rng = np.random.default_rng(5)
    limited = 0
    for ir in random_ir(rng, 400, 0.8 if braking else 1 / 3):
        brake = {"brake_fraction": rng.uniform(0, 1), "stop_distance": rng.uniform(0, 0.5)}
        accel = {"accel_max_mps2": ACCEL_MAX} if braking else {}
        params = fw.params(**ROBOT, **accel, **brake)
        planner = ModifiedAPF({"knowledge": "sensors", "aggregate": "sum", **brake})
        planner.reset(context(ACCEL_MAX if braking else None))
        position, target = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
        bearing = np.arctan2(*(target - position)[::-1])  # headings roughly goal-wards: fast
        pose, goal = (*position, wrap(bearing + rng.normal(0, 1))), tuple(target)
        ref, limit = planner.apf_reference(observation(pose, ir, goal))
        out = ApfOut()
        fw.lib.apf_plan(
            params, apf_config(fw, params), C.byref(c_obs(pose, ir, goal)), C.byref(out)
        )
        assert abs(wrap(out.theta - ref.theta[0])) <= 0.01 * 2 * np.pi
        assert abs(out.v - ref.v[0]) <= 0.01 * V_MAX
        assert out.force == pytest.approx(ref.extras["force"][0], rel=1e-4)
        assert out.obstacles == ref.extras["obstacles"][0]
        limited += bool(ref.v[0] == limit[0] > 0)
    print(f"braking {braking}: the limit bound in {limited} of 400")
    assert (limited > 10) == braking  # the limit bound often, and only when known


SEQUENCES = {
    # avoid_range = the IR range: with a 1.5 m range every ray reads within it, so the APF
    # direction is never clear and avoidance, once begun, never ends
    "ir range": ({"avoid_range": IR_MAX}, None),
    # the plugin's 1.5 m: readings of 0.8 m (nothing seen) count as Far; braking known
    "default range, braking": ({"brake_fraction": 0.8}, ACCEL_MAX),
}


@pytest.mark.parametrize("case", list(SEQUENCES))
def test_full_fapf_fc_step_agrees_over_a_sequence_with_state_carried(fw, case):
    """Planner modes (APF, avoiding, leaving) and the controllers' change of error carry over."""
    planner_params, accel_max = SEQUENCES[case]
    rng = np.random.default_rng(6)
    tuned = random_tuning(rng)
    accel: dict[str, float] = {} if accel_max is None else {"accel_max_mps2": accel_max}
    params = fw.params(**ROBOT, **tuned, **planner_params, **accel)
    planner, controller = FAPF(planner_params), FuzzyController(tuned)
    planner.reset(context(accel_max))
    controller.reset(context(accel_max))
    state = C.create_string_buffer(fw.lib.host_fapf_size())
    ctl = C.create_string_buffer(fw.lib.host_fuzzy_ctl_size())
    fw.lib.fapf_configure(state, params, DT)
    fw.lib.fapf_reset(state)
    fw.lib.fuzzy_ctl_build(ctl, params)
    fw.lib.fuzzy_ctl_configure(ctl, params, DT)
    fw.lib.fuzzy_ctl_reset(ctl)
    pose, ir, goal = np.array([0.0, 0.0, 0.3]), np.full(5, IR_MAX), (15.0, 2.0)
    v, sides, worst, unseen = 0.0, set(), 0.0, 0
    # phases of 3 s: obstacle ahead and on the right, clearing, ahead and on the left, clearing
    drift = np.array(
        [
            [-0.02, -0.03, -0.03, 0.01, 0.01],
            [0.04] * 5,
            [-0.02, 0.01, 0.01, -0.03, -0.03],
            [0.04] * 5,
        ]
    )
    for step in range(600):
        # a smooth random walk of pose, speed and readings, with obstacles coming and going
        bearing = np.arctan2(goal[1] - pose[1], goal[0] - pose[0])
        turn = 0.1 * wrap(bearing - pose[2]) + rng.normal(0, 0.08)  # roughly goal-wards
        pose += [0.02 * np.cos(pose[2]), 0.02 * np.sin(pose[2]), turn]
        pose[2] = wrap(pose[2])
        v = float(np.clip(v + rng.normal(0, 0.03), -0.2, 0.6))
        ir = np.clip(ir + rng.normal(0, 0.05, 5) + drift[step // 60 % 4], 0.1, IR_MAX)
        ir_mm = np.round(ir * 1000).astype(int)
        obs = observation(pose, ir_mm, goal, (v, 0.0))
        ref = planner.plan(obs)
        torque = controller.control(ref, obs).values[0]
        out, got = FapfOut(), (C.c_float * 2)()
        fw.lib.fapf_plan(state, params, C.byref(c_obs(pose, ir_mm, goal)), C.byref(out))
        fw.lib.fuzzy_ctl_step(ctl, params, out.v, out.theta, v, pose[2], got)
        sides.add(int(ref.extras["side"][0]))
        unseen += ref.extras["side"][0] != 0 and IR_MAX_MM in ir_mm
        assert out.risk == pytest.approx(ref.extras["risk"][0], abs=0.01), step
        assert abs(wrap(out.theta - ref.theta[0])) <= 0.01 * 2 * np.pi, step
        assert abs(out.v - ref.v[0]) <= 0.01 * V_MAX, step
        worst = max(worst, np.abs(np.array(got) - torque).max())
        assert np.abs(np.array(got) - torque).max() <= 0.01 * 2 * TAU_MAX, step
    print(f"FAPF-FC sequence {case}: worst torque |C - Python| = {worst:.5f} N m of {2 * TAU_MAX}")
    if case == "ir range":
        assert sides == {-1, 0, 1}  # every mode was exercised
    else:
        assert 0 in sides and len(sides) == 2 and unseen > 50  # followed with readings of nothing
