"""The compiled planners: per-episode parameters and state, any robot's observations, the
summation order the golden trajectories rely on."""

import numpy as np
import pytest
from fapf_plugins.planners.apf import dot, total
from fapf_plugins.planners.avoidance import Avoidance

from fapf_core.build import make
from fapf_core.interfaces import Context, Observation, RobotSpec, ray_groups

ANGLES = np.radians([0.0, -45, -90, 45, 90])
#: a batch of different settings: each episode must plan with its own
MIXED = {
    "apf": [{}, {"d0": 0.6, "aggregate": "nearest"}, {"eta": 2.0, "brake_fraction": 0.0}],
    "mapf": [{"n": 3.0, "d_star": 0.5}, {}, {"aggregate": "nearest", "zeta": 0.5}],
    "fapf": [{"avoid_range": 0.8}, {"aggregate": "nearest"}, {"trigger_risk": 0.9, "d0": 0.6}],
}


def context(batch: int) -> Context:
    spec = RobotSpec(
        *(np.full(batch, x) for x in (1.87, 0.5, 0.3, 0.25, 0.3)), "torque", np.full(batch, 1.2)
    )
    return Context(world=None, spec=spec, dt=0.05, batch=batch)


def observations(steps: int, batch: int, seed: int = 0) -> list[Observation]:
    """The robot moving goal-wards, turning at random; obstacles coming close and clearing
    in phases of 50 periods."""
    rng = np.random.default_rng(seed)
    pose = np.column_stack((rng.uniform(-1, 1, (batch, 2)), rng.uniform(-3, 3, batch)))
    ir = rng.uniform(0.1, 0.8, (batch, 5))
    out = []
    for step in range(steps):
        pose += rng.normal([0.02, 0.0, 0.0], [0.01, 0.01, 0.1], pose.shape)
        drift = -0.02 if step // 50 % 2 == 0 else 0.04
        ir = np.clip(ir + rng.normal(drift, 0.05, ir.shape), 0.1, 0.8)
        out.append(
            Observation(
                np.zeros(batch),
                pose.copy(),
                np.zeros((batch, 2)),
                ir.copy(),
                np.tile(ANGLES, (batch, 1)),
                np.full(batch, 0.8),
                np.tile([5.0, 1.0], (batch, 1)),
            )
        )
    return out


def rows(obs: Observation, b: int) -> Observation:
    """Episode b of a batched observation, alone."""
    pick = slice(b, b + 1)
    return Observation(
        *(x[pick] for x in (obs.t, obs.pose, obs.velocity, obs.ir, obs.ir_angles, obs.ir_max)),
        obs.goal[pick],
    )


@pytest.mark.parametrize("name", list(MIXED))
def test_each_episode_plans_with_its_own_parameters_as_if_alone(name):
    params = MIXED[name]
    batched = make("planner", name, params)
    batched.reset(context(len(params)))
    alone = [make("planner", name, [p]) for p in params]
    for planner in alone:
        planner.reset(context(1))
    seen = set()
    for obs in observations(200, len(params)):
        ref = batched.plan(obs)
        for b, planner in enumerate(alone):
            own = planner.plan(rows(obs, b))
            assert (ref.v[b], ref.theta[b]) == (own.v[0], own.theta[0])
            assert {k: v[b] for k, v in ref.extras.items()} == {
                k: v[0] for k, v in own.extras.items()
            }
        seen.update(ref.extras.get("side", []))
    assert name != "fapf" or seen == {-1.0, 0.0, 1.0}  # every avoidance mode was exercised


def test_observations_without_ray_groups_or_with_a_changing_layout_plan_the_same():
    """A robot may hand over no ray groups (they are computed) and reuse a writeable array
    for its sensor directions (they are read again each period)."""
    obs = observations(1, 2)[0]
    grouped = Observation(**{**vars(obs), "ir_groups": ray_groups(obs.ir_angles)})
    planner = make("planner", "mapf", [{}] * 2)
    planner.reset(context(2))
    assert np.array_equal(planner.plan(obs).theta, planner.plan(grouped).theta)
    assert np.array_equal(obs.ir_groups, grouped.ir_groups)

    obs.ir_angles[:] = obs.ir_angles[:, ::-1]  # the same array, new directions
    obs.ir_groups = None
    fresh = make("planner", "mapf", [{}] * 2)
    fresh.reset(context(2))
    assert np.array_equal(planner.plan(obs).theta, fresh.plan(obs).theta)


@pytest.mark.parametrize("k", [*range(0, 20), 23, 40])
def test_sums_over_obstacle_points_keep_numpys_order(k):
    """Bit for bit as np.add.reduce and np.einsum("bk,bk->b"), which the golden trajectories
    were recorded with (map knowledge has more than eight points: numpy's blocks differ)."""
    rng = np.random.default_rng(k)
    for _ in range(50):
        a = rng.normal(size=(1, k)) * 10.0 ** rng.integers(-6, 6, (1, k))
        b = rng.normal(size=(1, k))
        assert total(a[0]) == np.add.reduce(a, axis=1)[0]
        assert dot(a[0], b[0]) == np.einsum("bk,bk->b", a, b)[0]


def test_the_avoidance_layer_evaluates_its_fuzzy_systems():
    """risk, turn and speed from the packed tables equal the Mamdani systems, clipped."""
    avoid = Avoidance()
    front, side = (x.ravel() for x in np.meshgrid(*[np.linspace(-0.1, 1.1, 61)] * 2))
    turn, speed = avoid.follow(front, side)
    assert np.array_equal(avoid.risk(front, side), np.clip(avoid.risk_system(front, side), 0, 1))
    assert np.array_equal(turn, np.clip(avoid.turn_system(front, side), -np.pi / 8, np.pi / 2))
    assert np.array_equal(speed, np.clip(avoid.speed_system(front, side), 0, 1))
