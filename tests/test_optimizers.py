"""The built-in optimisers (PSO, DE): they solve the classic test functions within budget, are
reproducible, keep every point in the box, count honestly and refuse bad settings."""

from __future__ import annotations

import numpy as np
import pytest
from fapf_plugins.optimizers import DE, PSO
from fapf_plugins.optimizers._base import minimize

from fapf_core.errors import ConfigError
from fapf_core.interfaces import Optimizer
from fapf_core.registry import get_registry


def sphere(x: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", x, x)


def rosenbrock(x: np.ndarray) -> np.ndarray:
    return (100.0 * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1.0 - x[:, :-1]) ** 2).sum(axis=1)


def rastrigin(x: np.ndarray) -> np.ndarray:
    return 10.0 * x.shape[1] + (x * x - 10.0 * np.cos(2.0 * np.pi * x)).sum(axis=1)


BOX = {sphere: (-5.12, 5.12), rosenbrock: (-5.0, 10.0), rastrigin: (-5.12, 5.12)}
BUDGET = {2: (20, 200), 10: (30, 500), 30: (40, 1500)}  # dimension -> (particles, iterations)
SIZE = {PSO: "swarm_size", DE: "population_size"}


def run(cls: type, fun, dim: int, seed: int = 0, **settings) -> float:
    lo, hi = BOX[fun]
    n, iterations = BUDGET[dim]
    params = {SIZE[cls]: n, "iterations": iterations, **settings}
    return minimize(cls([lo] * dim, [hi] * dim, params, seed=seed), fun).fun


def median_best(cls: type, fun, dim: int, seeds: int = 5, **settings) -> float:
    return float(np.median([run(cls, fun, dim, seed, **settings) for seed in range(seeds)]))


# Thresholds: the median of 5 seeds; a random search with the same budget reaches only about
# 1e-3 / 12 / 110 (sphere), 5e-3 / 4e3 / 4e5 (Rosenbrock), 0.24 / 68 / 340 (Rastrigin).
@pytest.mark.parametrize(
    ("fun", "dim", "threshold"),
    [
        (sphere, 2, 1e-12),
        (sphere, 10, 1e-12),
        (sphere, 30, 1e-10),
        (rosenbrock, 2, 1e-4),
        (rosenbrock, 10, 10.0),
        (rosenbrock, 30, 100.0),
        (rastrigin, 2, 1e-6),
        (rastrigin, 10, 15.0),
        (rastrigin, 30, 100.0),
    ],
    ids=lambda v: getattr(v, "__name__", str(v)),
)
def test_pso_reaches_threshold_within_budget(fun, dim: int, threshold: float) -> None:
    assert median_best(PSO, fun, dim) < threshold


@pytest.mark.parametrize(
    "settings",
    [
        {"topology": "gbest", "mode": "constriction"},
        {"topology": "ring", "mode": "constriction"},
        {"topology": "ring", "neighbours": 3, "mode": "constriction"},
        {"topology": "gbest", "mode": "linear"},
        {"topology": "ring", "mode": "linear"},
        {"topology": "gbest", "mode": "constant", "w_start": 0.7, "c1": 1.5, "c2": 1.6},
        {"topology": "gbest", "bounds": "periodic"},
        {"topology": "ring", "bounds": "periodic", "vmax": 2.0},
    ],
    ids=str,
)
def test_every_topology_and_mode_solves_sphere_and_rosenbrock(settings: dict) -> None:
    assert median_best(PSO, sphere, 10, seeds=3, **settings) < 1e-6
    assert median_best(PSO, rosenbrock, 10, seeds=3, **settings) < 10.0


@pytest.mark.parametrize(("fun", "threshold"), [(sphere, 1e-12), (rosenbrock, 10.0)])
@pytest.mark.parametrize("strategy", ["best1bin", "rand1bin"])
def test_de_solves_sphere_and_rosenbrock(fun, threshold: float, strategy: str) -> None:
    assert median_best(DE, fun, 10, seeds=3, strategy=strategy, iterations=1000) < threshold


def test_constriction_is_the_equivalent_inertia_form() -> None:
    """Clerc's chi (v + phi r (p - x) ...) with phi = 2.05 equals w = chi, c = chi * phi."""
    a = minimize(PSO([-5] * 5, [5] * 5, {"iterations": 50}, seed=3), rastrigin)
    b = minimize(
        PSO(
            [-5] * 5,
            [5] * 5,
            {"iterations": 50, "mode": "constant", "w_start": 0.729, "c1": 1.49445, "c2": 1.49445},
            seed=3,
        ),
        rastrigin,
    )
    assert a.history == b.history


def test_ring_spanning_the_swarm_is_gbest() -> None:
    """With 2k+1 = N every neighbourhood is the whole swarm: the same trajectory as gbest."""
    box = ([-5] * 4, [10] * 4)
    gbest = minimize(PSO(*box, {"swarm_size": 11, "iterations": 60}, seed=1), rosenbrock)
    ring = PSO(
        *box, {"swarm_size": 11, "iterations": 60, "topology": "ring", "neighbours": 5}, seed=1
    )
    narrow = PSO(*box, {"swarm_size": 11, "iterations": 60, "topology": "ring"}, seed=1)
    assert minimize(ring, rosenbrock).history == gbest.history
    assert minimize(narrow, rosenbrock).history != gbest.history


def test_linear_inertia_runs_from_w_start_to_w_end() -> None:
    opt = PSO([0] * 2, [1] * 2, {"iterations": 11, "mode": "linear", "w_start": 0.9, "w_end": 0.4})
    weights = []
    while opt.stop_reason is None:
        x = opt.ask()
        if opt.iterations:
            weights.append(opt.inertia())
        opt.tell(x, sphere(x))
    assert len(weights) == 10
    assert weights[0] == pytest.approx(0.9) and weights[-1] == pytest.approx(0.4)
    assert np.all(np.diff(weights) < 0)


@pytest.mark.parametrize("cls", [PSO, DE])
def test_same_seed_same_run_other_seed_other_run(cls: type) -> None:
    def trajectory(seed: int) -> list[np.ndarray]:
        opt = cls([-5, 0, 1], [5, 2, 3], {"iterations": 20}, seed=seed)
        asked, copies = [], []
        while opt.stop_reason is None:
            x = opt.ask()
            asked.append(x)
            copies.append(x.copy())
            opt.tell(x, rastrigin(x))
        assert all(np.array_equal(a, c) for a, c in zip(asked, copies, strict=True))  # untouched
        return copies

    first, again, other = trajectory(7), trajectory(7), trajectory(8)
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not np.array_equal(first[0], other[0])
    assert not np.array_equal(first[-1], other[-1])


@pytest.mark.parametrize(
    ("cls", "settings"), [(PSO, {}), (PSO, {"bounds": "periodic"}), (DE, {})], ids=str
)
def test_points_asked_are_always_inside_the_box(cls: type, settings: dict) -> None:
    """The optimum of this tilted function lies outside the box, so the swarm presses on it."""
    lower, upper = np.array([-1.0, 2.0, -30.0, 0.0]), np.array([1.0, 2.5, 10.0, 1e-3])
    opt = cls(lower, upper, {"iterations": 200, **settings}, seed=0)
    while opt.stop_reason is None:
        x = opt.ask()
        assert x.shape == (30, 4)
        assert np.all(x >= lower) and np.all(x <= upper)
        opt.tell(x, x @ np.array([1.0, -1.0, 1.0, 1.0]))
    if not settings:  # on a torus the edge is a cliff, not a wall to settle against
        np.testing.assert_allclose(opt.result().x, [-1.0, 2.5, -30.0, 0.0], atol=1e-6)


def test_pso_velocity_is_clamped() -> None:
    opt = PSO([0] * 3, [10, 20, 40], {"vmax": 0.1, "iterations": 30}, seed=0)
    while opt.stop_reason is None:
        x = opt.ask()
        assert np.all(np.abs(opt.v) <= [1.0, 2.0, 4.0])
        opt.tell(x, -sphere(x))  # maximises the distance: particles race to the corners


@pytest.mark.parametrize("cls", [PSO, DE])
def test_counts_stop_reason_and_history(cls: type) -> None:
    opt = cls([0] * 3, [1] * 3, {SIZE[cls]: 12, "iterations": 7}, seed=0)
    for i in range(7):
        assert opt.stop_reason is None
        x = opt.ask()
        assert opt.ask() is x  # asking again before tell returns the same batch
        opt.tell(x, sphere(x))
        res = opt.result()
        assert (res.iterations, res.evaluations) == (i + 1, 12 * (i + 1))
    assert opt.stop_reason == "budget"
    res = opt.result()
    assert res.reason == "budget" and len(res.history) == 7
    bests = [best for best, _ in res.history]
    assert bests == sorted(bests, reverse=True) and bests[-1] == res.fun
    assert res.fun == pytest.approx(float(sphere(res.x[None])[0]))
    assert res.to_record()["evaluations"] == 84


@pytest.mark.parametrize("cls", [PSO, DE])
def test_patience_stops_with_tolerance(cls: type) -> None:
    opt = cls([0] * 2, [1] * 2, {"iterations": 100, "patience": 4}, seed=0)
    res = minimize(opt, lambda x: np.ones(len(x)))
    assert res.reason == "tolerance" and res.iterations == 5  # the first tell, then 4 stale


def test_result_is_valid_mid_run_and_marked_running() -> None:
    opt = PSO([-5] * 2, [5] * 2, {"iterations": 50}, seed=0)
    for _ in range(3):
        x = opt.ask()
        opt.tell(x, sphere(x))
    res = opt.result()
    assert res.reason == "running" and res.iterations == 3 and np.isfinite(res.fun)
    assert opt.stop_reason is None


@pytest.mark.parametrize("cls", [PSO, DE])
def test_protocol_errors_are_clear(cls: type) -> None:
    opt = cls([0], [1], seed=0)
    with pytest.raises(RuntimeError, match="no result before the first tell"):
        opt.result()
    with pytest.raises(RuntimeError, match="without a pending ask"):
        opt.tell(np.zeros((30, 1)), np.zeros(30))
    x = opt.ask()
    with pytest.raises(ValueError, match=r"fitness must have shape \(30,\)"):
        opt.tell(x, np.zeros(29))
    with pytest.raises(ValueError, match=r"x must have shape \(30, 1\)"):
        opt.tell(np.zeros((30, 2)), np.zeros(30))


def test_nan_fitness_never_becomes_best() -> None:
    opt = PSO([-1] * 2, [1] * 2, {"iterations": 20}, seed=0)
    res = minimize(opt, lambda x: np.where(x[:, 0] > 0, np.nan, sphere(x)))
    assert np.isfinite(res.fun) and res.x[0] <= 0


def test_repaired_points_may_be_told() -> None:
    opt = PSO([-1] * 2, [1] * 2, {"iterations": 2}, seed=0)
    x = opt.ask().copy()
    x[0] = 0.0
    opt.tell(x, sphere(x))
    assert opt.result().fun == 0.0 and np.array_equal(opt.result().x, [0.0, 0.0])


@pytest.mark.parametrize(
    ("cls", "settings", "field"),
    [
        (PSO, {"swarm_size": 0}, "swarm_size"),
        (PSO, {"iterations": 0}, "iterations"),
        (PSO, {"vmax": 0.0}, "vmax"),
        (PSO, {"topology": "star"}, "topology"),
        (PSO, {"swarmsize": 10}, "swarmsize"),
        (PSO, {"swarm_size": 10, "topology": "ring", "neighbours": 5}, "neighbours"),
        (DE, {"population_size": 3}, "population_size"),
        (DE, {"f_min": 0.9, "f_max": 0.5}, "f_min"),
    ],
)
def test_bad_settings_are_refused_naming_the_field(
    cls: type[Optimizer], settings: dict, field: str
) -> None:
    with pytest.raises(ConfigError) as err:
        cls([0], [1], settings)
    assert err.value.field == field and err.value.source == cls.name
    assert field in str(err.value)


def test_unknown_setting_suggests_the_right_name() -> None:
    with pytest.raises(ConfigError, match="did you mean 'swarm_size'"):
        PSO([0], [1], {"swarmsize": 10})


def test_bad_box_is_refused() -> None:
    with pytest.raises(ValueError, match="lower < upper"):
        PSO([0, 1], [1, 1])


@pytest.mark.parametrize(("name", "cls"), [("pso", PSO), ("de", DE)])
def test_registry_finds_the_optimizers(name: str, cls: type) -> None:
    found = get_registry().get("optimizer", name)
    assert found is cls and issubclass(found, Optimizer)
    assert found.summary and found.Params is cls.Params


@pytest.mark.parametrize("mode", ["constriction", "linear"])  # linear: w is in the block too
def test_random_blocks_do_not_change_the_trajectory(mode: str) -> None:
    def history(block: int) -> list:
        opt = PSO([-5] * 3, [5] * 3, {"swarm_size": 7, "iterations": 40, "mode": mode}, seed=4)
        opt._block = block
        return minimize(opt, rastrigin).history

    assert history(1) == history(3) == history(1000)


@pytest.mark.parametrize("cls", [PSO, DE])
def test_patience_is_reset_by_every_improvement(cls: type) -> None:
    """The same member stays best and improves every time: never stale."""
    opt = cls([0] * 2, [1] * 2, {"iterations": 30, "patience": 1}, seed=0)
    while opt.stop_reason is None:
        x = opt.ask()
        fitness = np.full(len(x), 10.0)
        fitness[0] = -opt.iterations
        opt.tell(x, fitness)
    assert opt.stop_reason == "budget" and opt.result().fun == -29.0
