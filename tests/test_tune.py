"""`fapf tune`: tuning improves the objective, the file it writes loads and runs, its provenance,
Ctrl-C, bad arguments, plots, and the shipped tuned parameters (studies/tuned)."""

import os
import select
import signal
import subprocess
import sys
import time
import tomllib

import numpy as np
import pytest
from fapf_testing import ROOT, episode
from PIL import Image

from fapf_core.build import load_params_file
from fapf_core.cli import main
from fapf_core.tune import tune

TUNED = ROOT / "studies" / "tuned"
PAPER_SCENARIOS = ["fig13a", "gnron", "ushape", "static_moving", "moving_target", "maze"]
NOISY = {"ir_noise_std": 0.02}
HELD_OUT_SEEDS = [10, 11, 12]  # the shipped files were tuned on seeds 0 and 1
SHORT = """
name = "short"
description = "test: a 4 m run past one obstacle, starting off the goal line"
bounds = [-2.0, -3.0, 7.0, 4.0]
time_limit = 30.0
[start]
pose = [0.0, 0.0, -0.6]
[goal]
position = [4.0, 1.0]
tolerance = 0.15
[[circles]]
center = [2.0, 1.2]
radius = 0.25
"""
FLC_GAINS = "controller.velocity_k_e,controller.azimuth_k_e,controller.azimuth_u_c3"


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "short.toml"
    path.write_text(SHORT)
    return str(path)


def _tune_args(short, out, *extra):
    return [
        "tune",
        *("--planner", "fapf", "--controller", "fuzzy", "--scenario", short),
        *("--tune", FLC_GAINS, "--set", "optimizer.swarm_size=4", "--out", str(out)),
        *extra,
    ]


@pytest.fixture(scope="module")
def tuned_file(short, tmp_path_factory):
    """A real, small `fapf tune` run of three fuzzy parameters, with both plots."""
    from fapf_testing import run_cli

    folder = tmp_path_factory.mktemp("tuned")
    out = folder / "fc.toml"
    args = _tune_args(short, out, "--iterations", "2", "--seeds", "0", "--no-progress")
    args += ["--plot", str(folder / "conv.png"), "--plot-memberships", str(folder / "mf.png")]
    done = run_cli(*args)
    assert done.returncode == 0, done.stderr
    return out


def test_tuning_improves_the_objective_over_the_defaults(short):
    result = tune(
        [short],
        {"planner": "fapf", "controller": "pid"},
        names=["controller"],
        seeds=[0],
        settings={"swarm_size": 8},
        iterations=5,  # 40 points: an improvement that does not hang on one random stream
    )
    defaults = episode(short, "fapf", "pid", record=False).metrics
    assert defaults["success"][0]
    assert result.baseline["fitness"] == defaults["mse"][0]  # the base point is the defaults
    assert result.best["fitness"] < result.baseline["fitness"]
    best = [b for b, _ in result.optimum.history]
    assert best == sorted(best, reverse=True) and best[-1] == result.best["fitness"]
    again = episode(short, "fapf", "pid", controller_params=result.tuned["controller"])
    assert again.metrics["mse"][0] == result.best["mse"]  # the tuned values reproduce it


def test_the_written_file_loads_and_runs_with_the_tuned_values(tuned_file, short, cli):
    roles = load_params_file(tuned_file)
    assert roles["controller"]["name"] == "fuzzy" and roles["planner"]["name"] == "fapf"
    assert set(roles["controller"]["params"]) == {n.split(".")[1] for n in FLC_GAINS.split(",")}
    assert "robot" not in roles  # robot settings are conditions: provenance only
    done = cli("run", short, "--params", str(tuned_file))
    assert done.returncode == 0, done.stderr
    best = tomllib.loads(tuned_file.read_text())["provenance"]["best"]
    assert f"{best['mse']:.3f}" in done.stdout and "controller fuzzy" in done.stdout


def test_the_provenance_says_how_the_file_was_made(tuned_file, short):
    prov = tomllib.loads(tuned_file.read_text())["provenance"]
    assert prov["command"].startswith("fapf tune --planner fapf --controller fuzzy")
    assert prov["scenarios"] == ["short"] and prov["seeds"] == [0]
    assert prov["tuned"] == FLC_GAINS.split(",")
    assert prov["objective"]["weights"] == {
        "mse": 1.0,
        "time": 0.0,
        "distance": 0.0,
        "collision": 1.0,
        "failure": 1.0,
    }
    assert prov["optimizer"]["name"] == "pso" and prov["optimizer"]["settings"]["swarm_size"] == 4
    assert prov["budget"] == {**prov["budget"], "iterations": 2, "evaluations": 8}
    assert prov["budget"]["reason"] == "budget"
    assert len(prov["history"]["best"]) == len(prov["history"]["mean"]) == 2
    assert prov["best"]["fitness"] <= prov["baseline"]["fitness"]
    assert prov["fapf_version"] and prov["date"].startswith("20")


def test_plots_show_convergence_and_memberships(tuned_file):
    for name, min_size in (("conv.png", (500, 300)), ("mf.png", (1000, 1000))):
        image = Image.open(tuned_file.parent / name)
        assert image.format == "PNG" and image.size >= min_size
        assert len(np.unique(np.asarray(image.convert("L")))) > 10  # drawn, not blank


def _wait_for(stream, text: str, timeout: float) -> str:
    """Read a pipe until `text` shows up (tqdm writes without newlines)."""
    seen, deadline = b"", time.monotonic() + timeout
    while text.encode() not in seen:
        left = deadline - time.monotonic()
        assert left > 0, f"no {text!r} after {timeout} s: {seen[-500:]!r}"
        if select.select([stream], [], [], left)[0]:
            chunk = os.read(stream.fileno(), 4096)
            assert chunk, f"process ended: {seen[-500:]!r}"
            seen += chunk
    return seen.decode(errors="replace")


def test_ctrl_c_keeps_the_best_so_far_and_writes_the_file(short, tmp_path):
    out = tmp_path / "interrupted.toml"
    exe = os.path.join(os.path.dirname(sys.executable), "fapf")
    args = [exe, *_tune_args(short, out, "--iterations", "10000")]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    with subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env) as proc:
        _wait_for(proc.stderr, "best=", timeout=60)  # at least one scored iteration
        proc.send_signal(signal.SIGINT)
        stdout, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, stdout
    assert b"interrupted" in stdout
    prov = tomllib.loads(out.read_text())["provenance"]
    assert prov["budget"]["reason"] == "interrupted"
    assert 1 <= prov["budget"]["iterations"] < 10000
    assert prov["best"]["fitness"] == min(prov["history"]["best"])
    assert load_params_file(out)["controller"]["params"]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--tune", "controller.kp_velcity"], "did you mean 'kp_velocity'"),
        (["--tune", "robot"], "no tunable parameter"),
        (["--weights", "tme=0.1"], "did you mean 'time'"),
        (["--weights", "time=-1"], "must be >= 0"),
        (["--seeds", "0,x"], "expected integers"),
        (["--set", "optimizer.swarm_size=1"], "swarm_size"),
        (["--optimizer", "psoo"], "did you mean 'pso'"),
        (["--set", "planner.zeta=100"], "outside the allowed range"),
        (["--iterations", "0"], "must be >= 1"),
        (["--cap", "0.5"], "--cap: 0.5: expected a factor >= 1"),
        (["--vary", "robot.payload_mass=50"], "expected a non-empty list of values"),
        (["--vary", "robot.payload_mass=[0, 500]"], "outside the allowed range"),
        (["--vary", "planner.zeta=[1, 2]"], "is also tuned"),
        (["--vary", "robt.payload_mass=[0]"], "did you mean 'robot'"),
    ],
)
def test_bad_arguments_exit_2_and_write_nothing(short, tmp_path, capsys, extra, message):
    out = tmp_path / "never.toml"
    assert main(["tune", "--scenario", short, "--out", str(out), "--no-progress", *extra]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_bad_argument_is_refused_before_a_dask_cluster_starts(short, tmp_path):
    """Every argument is checked before the executor opens: no LocalCluster for a typo."""
    out = tmp_path / "never.toml"
    args = ["tune", "--scenario", short, "--out", str(out), "--executor", "dask"]
    code = (
        "import sys; from fapf_core.cli import main; "
        f"code = main({[*args, '--tune', 'controller.kp_velcity']!r}); "
        "print(code, 'distributed' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.split() == ["2", "False"], done.stderr  # refused; dask never imported
    assert "did you mean 'kp_velocity'" in done.stderr and not out.exists()


def test_varied_conditions_average_the_runs_of_each_condition(short, tmp_path):
    """Robust tuning: with --vary, a point's fitness is the mean over every condition, each run
    exactly as a tuning with that value fixed would run it; the provenance records it."""
    from fapf_core.objective import Objective
    from fapf_core.scenario import load_scenario
    from fapf_core.tune import resolve_plugins, search_space

    plugins = resolve_plugins({"planner": "mapf", "controller": "pid"})
    base = {"robot": dict(NOISY), "planner": {}, "controller": {}}
    space = search_space(plugins, base, ["controller.kp_velocity"])
    points = np.array([[space.start[0]], [space.upper[0]]])
    payloads = [{"robot": {"payload_mass": m}} for m in (0.0, 50.0)]

    def objective(**kwargs):
        return Objective([load_scenario(short)], plugins, base, space, seeds=[0, 1], **kwargs)

    both = objective(conditions=payloads).evaluate(points).fitness
    alone = [objective(conditions=[c]).evaluate(points).fitness for c in payloads]
    assert both == pytest.approx(np.mean(alone, axis=0), rel=1e-12)
    assert not np.allclose(*alone)  # the payload matters, so the mean is over distinct runs

    out = tmp_path / "robust.toml"
    result = tune(
        [short],
        {"planner": "mapf", "controller": "pid"},
        params=base,
        names=["controller.kp_velocity"],
        seeds=[0],
        vary={"robot.payload_mass": [0.0, 50.0]},
        iterations=1,
        settings={"swarm_size": 4},
        out=out,
    )
    prov = tomllib.loads(out.read_text())["provenance"]
    assert prov["vary"] == {"robot.payload_mass": [0.0, 50.0]}
    assert prov["budget"]["episodes"] == 4 * 2  # 4 points x 2 conditions x 1 seed x 1 scenario
    assert "payload_mass" not in result.params.get("robot", {})


@pytest.mark.parametrize("executor", ["pool", "dask"])
def test_rollouts_on_an_executor_give_the_same_search(short, tmp_path, executor):
    """--executor splits each swarm into one rollout per worker (a process pool, a Dask
    LocalCluster); episodes do not depend on their batch, so the search is the same."""
    from fapf_core.objective import Objective
    from fapf_core.scenario import load_scenario
    from fapf_core.study.executor import open_executor
    from fapf_core.tune import resolve_plugins, search_space

    plugins = {"planner": "mapf", "controller": "pid"}
    names = ["controller.kp_velocity", "controller.kp_azimuth"]

    def run(runner=None):
        return tune(
            [short],
            plugins,
            params={"robot": NOISY},
            names=names,
            seeds=[0, 1],
            iterations=2,
            settings={"swarm_size": 5},
            executor=runner,
        ).optimum

    alone = run()
    with open_executor(executor, 2, None) as runner:
        split = run(runner)
        space = search_space(resolve_plugins(plugins), {}, names)
        objective = Objective([load_scenario(short)], resolve_plugins(plugins), {}, space)
        assert len(objective.rollouts(np.zeros((5, 2)), runner.workers)) == 2
    assert split.history == alone.history and np.array_equal(split.x, alone.x)


def test_rollouts_are_cut_only_as_far_as_the_workers_need_and_go_longest_first(short, tmp_path):
    """One rollout per scenario while there are enough scenarios for the workers (a smaller
    batch costs nearly as much per step); the longest scenario is handed out first."""
    from fapf_core.objective import Objective
    from fapf_core.scenario import load_scenario
    from fapf_core.tune import resolve_plugins, search_space

    near_text = SHORT.replace('"short"', '"near"').replace("time_limit = 30.0", "time_limit = 60.0")
    (tmp_path / "near.toml").write_text(near_text.replace("[4.0, 1.0]", "[1.0, -0.6]"))
    plugins = resolve_plugins({"planner": "mapf", "controller": "pid"})
    space = search_space(plugins, {}, ["controller.kp_velocity"])
    scenarios = [load_scenario(short), load_scenario(tmp_path / "near.toml")]
    objective = Objective(scenarios, plugins, {}, space, seeds=[0, 1])
    points = np.tile(space.start, (4, 1))

    def plan(workers):
        return [(t.scenario.name, len(t.seeds)) for t in objective.rollouts(points, workers)]

    assert plan(1) == plan(2) == [("near", 8), ("short", 8)]  # by time limit before any run
    assert plan(3) == plan(4) == [("near", 4), ("near", 4), ("short", 4), ("short", 4)]
    objective.evaluate(points)
    assert objective.longest[1] < 0.5 * objective.longest[0]  # the 1 m run is the short one
    assert plan(2) == [("short", 8), ("near", 8)]


def test_a_named_parameter_is_tuned_even_if_not_declared_tunable(short, tmp_path):
    """d0 (the obstacle influence distance) is not in the planner's default set, but bounded."""
    out = tmp_path / "d0.toml"
    args = ["tune", "--planner", "fapf", "--scenario", short, "--tune", "planner.zeta,planner.d0"]
    args += ["--iterations", "2", "--set", "optimizer.swarm_size=3", "--out", str(out)]
    assert main([*args, "--no-progress"]) == 0
    file = tomllib.loads(out.read_text())
    assert file["provenance"]["tuned"] == ["planner.zeta", "planner.d0"]
    d0 = load_params_file(out)["planner"]["params"]["d0"]
    assert 0.1 <= d0 <= 5.0  # inside its declared bounds


def test_tuning_on_a_scenario_source_range(tmp_path, monkeypatch):
    """--scenario barn:0-1 tunes on both BARN maps (data under $FAPF_DATA)."""
    monkeypatch.setenv("FAPF_DATA", str(ROOT / "tests" / "data"))
    out = tmp_path / "barn.toml"
    args = ["tune", "--planner", "fapf", "--scenario", "barn:0-1", "--tune", "planner.zeta"]
    args += ["--iterations", "1", "--set", "optimizer.swarm_size=2", "--out", str(out)]
    assert main([*args, "--no-progress"]) == 0
    prov = tomllib.loads(out.read_text())["provenance"]
    assert prov["scenarios"] == ["barn_0", "barn_1"]
    assert prov["budget"]["episodes"] == 2 * 2  # 2 points x 2 maps


def test_capping_stops_the_slow_points_and_leaves_the_arrivals_unchanged(short, tmp_path):
    """--cap: once every case has arrived, episodes stop at cap x the slowest case's fastest
    arrival and count as timeouts; an episode that arrives within the cap is unchanged."""
    from fapf_core.objective import Objective
    from fapf_core.scenario import load_scenario
    from fapf_core.tune import resolve_plugins, search_space

    plugins = resolve_plugins({"planner": "mapf", "controller": "pid"})
    space = search_space(plugins, {}, ["planner.zeta"])
    fast, slow, slower = [2.0], [0.5], [0.2]  # attractive gains: about 9, 11 and 23 s here

    def objective(cap=None):
        return Objective([load_scenario(short)], plugins, {}, space, seeds=[0, 1], cap=cap)

    plain, capped = objective(), objective(cap=1.5)
    first = np.array([fast, slower])
    assert np.array_equal(capped.evaluate(first).fitness, plain.evaluate(first).fitness)
    arrival = capped.fastest.max()
    assert capped.loop_settings()[0].max_time == pytest.approx(1.5 * arrival)
    points = np.array([fast, slow, slower])
    m, m_plain = capped.episodes(points)[0], plain.episodes(points)[0]
    assert m_plain["success"].all()
    for k in ("time", "mse", "distance", "success"):
        assert np.array_equal(m[k][:2], m_plain[k][:2]), k  # arrived within the cap
    assert not m["success"][2].any() and set(m["reason"][2]) == {"timeout"}
    assert m["time"][2] == pytest.approx([1.5 * arrival] * 2, abs=0.05)
    refused = tmp_path / "refused.toml"
    assert main(["tune", "--scenario", short, "--out", str(refused), "--cap", "0.5"]) == 2
    assert not refused.exists()
    out = tmp_path / "capped.toml"
    tune(
        [short],
        plugins,
        names=["planner.zeta"],
        iterations=2,
        cap=1.5,
        out=out,
        settings={"swarm_size": 3},
    )
    assert tomllib.loads(out.read_text())["provenance"]["objective"]["cap"] == 1.5


def test_an_output_folder_that_does_not_exist_is_refused(short, tmp_path, capsys):
    assert main(["tune", "--scenario", short, "--out", str(tmp_path / "no" / "x.toml")]) == 2
    assert "folder does not exist" in capsys.readouterr().err


def test_membership_plot_needs_the_fuzzy_controller(short, tmp_path, capsys):
    args = ["--controller", "pid", "--plot-memberships", str(tmp_path / "m.png")]
    assert main(["tune", "--scenario", short, "--out", str(tmp_path / "x.toml"), *args]) == 2
    assert "needs --controller fuzzy" in capsys.readouterr().err


# --- the shipped tuned parameters -------------------------------------------------------------


@pytest.mark.parametrize("name", ["fapf_pid", "fapf_fc", "apf"])
def test_shipped_files_come_from_a_documented_tune_run_that_improved(name):
    path = TUNED / f"{name}.toml"
    prov = tomllib.loads(path.read_text())["provenance"]
    assert prov["command"] in (TUNED / "README.md").read_text()
    assert f"--out studies/tuned/{name}.toml" in prov["command"]
    assert prov["best"]["fitness"] < prov["baseline"]["fitness"]
    roles = load_params_file(path)
    for item in prov["tuned"]:
        role, name = item.split(".")
        assert name in roles[role]["params"]


PAYLOADS = [0.0, 50.0]  # kg, Table 5


@pytest.mark.parametrize("scheme", ["fapf_pid", "fapf_fc"])
@pytest.mark.parametrize("scenario", PAPER_SCENARIOS)
def test_with_the_shipped_parameters_both_reach_every_paper_scenario(scenario, scheme):
    """On noise seeds the tuning never saw, with and without the 50 kg load (one rollout)."""
    roles = load_params_file(TUNED / f"{scheme}.toml")
    runs = [(seed, mass) for mass in PAYLOADS for seed in HELD_OUT_SEEDS]
    metrics = episode(
        scenario,
        roles["planner"]["name"],
        roles["controller"]["name"],
        batch=len(runs),
        seed=[seed for seed, _ in runs],
        planner_params=roles["planner"]["params"],
        controller_params=roles["controller"]["params"],
        robot_params=[{**NOISY, "payload_mass": mass} for _, mass in runs],
        record=False,
    ).metrics
    assert list(metrics["reason"]) == ["goal"] * len(runs), runs
    assert not metrics["collisions"].any()


@pytest.mark.parametrize("payload", PAYLOADS)
def test_on_the_ushape_both_schemes_follow_the_planners_speed_and_match_on_one_route(payload):
    """Why the paper's U-shape ordering (FAPF-FC faster) is not reproduced: both tuned
    controllers track the planner's speed reference closely, so on the same route out of the
    U they take the same time (within 3 %); which one is faster is the route's doing."""
    runs = {}
    for scheme in ("fapf_pid", "fapf_fc"):
        p = load_params_file(TUNED / f"{scheme}.toml")
        runs[scheme] = episode(
            "ushape",
            "fapf",
            p["controller"]["name"],
            batch=len(HELD_OUT_SEEDS),
            seed=HELD_OUT_SEEDS,
            planner_params=p["planner"]["params"],
            controller_params=p["controller"]["params"],
            robot_params={**NOISY, "payload_mass": payload},
        )
    for scheme, result in runs.items():
        lag = np.abs(result.trajectory["v_ref"] - result.trajectory["velocity"][..., 0])
        for b, end in enumerate(result.end_step):
            assert lag[:end, b].mean() < 0.06, (scheme, b)  # m/s, against about 0.4 m/s
    pid, fc = (runs[s].metrics for s in ("fapf_pid", "fapf_fc"))
    same_route = np.abs(pid["distance"] - fc["distance"]) < 1.0
    assert same_route.sum() >= 2
    assert fc["time"][same_route].mean() == pytest.approx(pid["time"][same_route].mean(), rel=0.03)
