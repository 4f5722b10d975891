"""Study files, trial ids, batching, executors, error rows, status and report (all for real)."""

from __future__ import annotations

import textwrap
import tomllib
from pathlib import Path

import pandas as pd
import pytest

import fapf_core
from fapf_core.build import load_params_file
from fapf_core.cli import main
from fapf_core.errors import ConfigError
from fapf_core.study import RUN_COLUMNS, load_study_file, run_study

SCENARIO = """\
name = "{name}"
bounds = [-1.0, -2.0, 4.0, 2.0]
time_limit = {limit}
[start]
pose = [0.0, 0.0, 0.0]
[goal]
position = [2.5, 0.0]
tolerance = 0.2
[[circles]]
center = [1.5, {y}]
radius = 0.2
"""

STUDY = """\
[study]
name = "mini"
description = "a small study for the tests"
scenarios = ["a.toml", "b.toml"]
seeds = [0, 1]

[output]
trajectories = true
trajectory_stride = 4

[executor]
name = "inprocess"
max_batch = {max_batch}

[params]
robot.ir_noise_std = 0.02

[sweep.grid]
robot.payload_mass = [0.0, 50.0]

[schemes.APF-PID]
planner = "apf"
controller = "pid"

[schemes.FAPF-FC]
planner = "mapf"
controller = "fuzzy"
"""


def write_study(folder: Path, extra: str = "", max_batch: int = 32, limit: float = 8.0) -> Path:
    """A study of 2 schemes x 2 short scenarios x 2 payloads x 2 seeds = 16 trials."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "a.toml").write_text(SCENARIO.format(name="short_a", y=0.6, limit=limit))
    (folder / "b.toml").write_text(SCENARIO.format(name="short_b", y=-0.5, limit=limit))
    path = folder / "study.toml"
    path.write_text(STUDY.format(max_batch=max_batch) + textwrap.dedent(extra))
    return path


def comparable(table: pd.DataFrame) -> pd.DataFrame:
    """The table without the columns that say how and when trials ran."""
    return table.drop(columns=[c for c in RUN_COLUMNS if c in table]).reset_index(drop=True)


# ---------------------------------------------------------------- validation


BAD = [
    (
        '[schemes.X]\nplanner = "apff"\ncontroller = "pid"\n',
        "schemes.X.planner",
        "did you mean 'apf'",
    ),
    (
        '[schemes.X]\nplanner = "apf"\ncontroller = "pid"\nparamz = 1\n',
        "schemes.X.paramz",
        "params",
    ),
    (
        '[schemes.X]\nplanner = "apf"\ncontroller = "pid"\n[schemes.X.params]\nplanner.zeta = -1\n',
        "schemes.X.params.planner.zeta",
        "outside the allowed range",
    ),
    (
        '[schemes.X]\nplanner = "apf"\ncontroller = "pid"\n[schemes.X.params]\nplanner.zetta = 1\n',
        "schemes.X.params.planner.zetta",
        "did you mean 'zeta'",
    ),
    (
        '[schemes.X]\nplanner = "apf"\ncontroller = "pid"\n[[schemes.X.sweep.zip]]\n'
        "planner.zeta = [1, 2]\nplanner.eta = [0.1]\n",
        "schemes.X.sweep.zip[0]",
        "all of one length",
    ),
    (
        '[schemes.X]\nplanner = "apf"\ncontroller = "pid"\n[schemes.X.tune]\n'
        'params = ["controller.kp_velocity"]\nscenarios = ["nowhere"]\n',
        "schemes.X.tune.scenarios",
        "not one of the study's scenarios",
    ),
    (
        '[schemes.X]\nplanner = "apf"\ncontroller = "pid"\n[schemes.X.tune]\n'
        'params = ["controller.kp_velcity"]\n',
        "schemes.X.tune.params",
        "did you mean 'kp_velocity'",
    ),
    (
        '[schemes.X]\nplanner = "apf"\ncontroller = "pid"\n[schemes.X.tune]\n'
        'params = ["controller.kp_velocity"]\nvary = { "robot.payload_mass" = [0.0, 500.0] }\n',
        "schemes.X.tune.vary",
        "outside the allowed range",
    ),
    (
        '[schemes.X]\nplanner = "apf"\ncontroller = "pid"\n[schemes.X.tune]\n'
        'params = ["controller.kp_velocity"]\ncap = 0.5\n',
        "schemes.X.tune.cap",
        "greater than or equal to 1",
    ),
]


@pytest.mark.parametrize(("extra", "key", "reason"), BAD)
def test_invalid_study_names_file_key_and_choices_and_writes_nothing(
    tmp_path, capsys, extra, key, reason
):
    path = write_study(tmp_path, extra)
    assert main(["study", "run", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {key}" in err and reason in err
    assert not (tmp_path / "results").exists()


def test_unknown_scenario_and_executor_list_choices(tmp_path):
    path = write_study(tmp_path)
    path.write_text(path.read_text().replace('"b.toml"', '"ushap"'))
    with pytest.raises(ConfigError, match=r"study.scenarios\[1\].*did you mean 'ushape'"):
        load_study_file(path)
    path = write_study(tmp_path)
    path.write_text(path.read_text().replace('name = "inprocess"', 'name = "dsk"'))
    with pytest.raises(ConfigError, match=r"executor.name.*did you mean 'dask'.*inprocess, pool"):
        load_study_file(path)


def test_invalid_study_exits_2_from_the_real_command(tmp_path, cli):
    path = write_study(tmp_path, '[schemes.X]\nplanner = "apf"\ncontroller = "pidd"\n')
    proc = cli("study", "run", str(path))
    assert proc.returncode == 2
    assert "schemes.X.controller: unknown controller 'pidd' (did you mean 'pid'?)" in proc.stderr
    assert not (tmp_path / "results").exists()


# ---------------------------------------------------------------- expansion and ids


def test_expansion_and_stable_ids(tmp_path):
    study = load_study_file(write_study(tmp_path))
    assert len(study.trials) == 16
    again = load_study_file(study.path)
    assert [t.trial_id for t in study.trials] == [t.trial_id for t in again.trials]
    assert len({t.trial_id for t in study.trials}) == 16
    (tmp_path / "b.toml").write_text(SCENARIO.format(name="short_b", y=-0.45, limit=8.0))
    moved = load_study_file(study.path)
    changed = [a.trial_id != b.trial_id for a, b in zip(study.trials, moved.trials, strict=True)]
    assert changed == [t.scenario_label == "b" for t in study.trials]  # content is hashed


def test_zip_and_sample_sweeps_are_seeded(tmp_path):
    extra = """
    [schemes.S]
    planner = "apf"
    controller = "pid"
    [[schemes.S.sweep.zip]]
    planner.zeta = [1.0, 2.0]
    planner.eta = [0.2, 0.4]
    [schemes.S.sweep.sample]
    n = 3
    seed = 7
    [schemes.S.sweep.sample.params]
    controller.kp_velocity = { uniform = [2.0, 8.0] }
    """
    study = load_study_file(write_study(tmp_path, extra))
    sampled = [t for t in study.trials if t.scheme == "S"]
    assert len(sampled) == 2 * 3 * 2 * 2 * 2  # zip x sample x payload x scenarios x seeds
    pairs = {(t.params["planner"]["zeta"], t.params["planner"]["eta"]) for t in sampled}
    assert pairs == {(1.0, 0.2), (2.0, 0.4)}
    gains = {t.params["controller"]["kp_velocity"] for t in sampled}
    assert len(gains) == 3 and all(2 <= g <= 8 for g in gains)
    assert gains == {
        t.params["controller"]["kp_velocity"]
        for t in load_study_file(study.path).trials
        if t.scheme == "S"
    }


# ---------------------------------------------------------------- running


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The mini study run in-process with the default batching."""
    folder = tmp_path_factory.mktemp("reference")
    study = load_study_file(write_study(folder))
    summary = run_study(study, progress=False)
    assert summary.ran == 16 and summary.failed == 0
    return folder, fapf_core.load_study(study.path)


def test_table_has_config_metrics_status_and_versions(reference):
    _, table = reference
    assert len(table) == 16 and (table["status"] == "ok").all()
    for column in (
        "trial_id",
        "scheme",
        "scenario",
        "seed",
        "planner",
        "planner.zeta",
        "robot.payload_mass",
        "success",
        "time",
        "distance",
        "collisions",
        "fapf_version",
        "planner_distribution",
        "controller_version",
        "wall_time",
    ):
        assert column in table, column
    assert set(table["batch_size"]) == {4}  # 2 payloads x 2 seeds per scheme and scenario


def test_batched_equals_unbatched(tmp_path, reference):
    study = load_study_file(write_study(tmp_path, max_batch=1))
    run_study(study, progress=False)
    table = fapf_core.load_study(study.path)
    assert set(table["batch_size"]) == {1}
    pd.testing.assert_frame_equal(comparable(table), comparable(reference[1]))


def test_pool_and_dask_give_the_same_table(tmp_path, reference):
    study = load_study_file(write_study(tmp_path))
    for executor in ("pool", "dask"):
        out = tmp_path / executor
        summary = run_study(study, out=out, executor=executor, workers=2, progress=False)
        assert summary.ran == 16
        table = fapf_core.load_study(out)
        pd.testing.assert_frame_equal(comparable(table), comparable(reference[1]))
        assert table["worker"].nunique() >= 1


def test_a_dask_run_with_nothing_left_to_do_starts_no_cluster(reference):
    """`fapf study run` opens its executor before it knows whether a stage or trial is left;
    the cluster itself starts at the first task."""
    from fapf_core.study.executor import open_executor

    folder, _ = reference  # every trial done
    with open_executor("dask", 2, None) as runner:
        summary = run_study(load_study_file(folder / "study.toml"), executor=runner, progress=False)
        assert summary.ran == 0 and summary.skipped == 16
        assert runner.client is None and runner.cluster is None


def test_trajectories_keyed_by_trial(reference):
    folder, table = reference
    ids = list(table["trial_id"][:2])
    traj = fapf_core.load_trajectories(folder / "results" / "mini", ids)
    assert set(traj["trial_id"]) == set(ids)
    assert {"step", "t", "x", "y", "v", "v_ref", "theta_ref"} <= set(traj.columns)
    assert (traj["step"] % 4 == 0).all()


def test_failing_trials_become_error_rows_and_the_study_goes_on(tmp_path):
    extra = """
    [schemes.BROKEN]
    planner = "apf"
    controller = "pid"
    [schemes.BROKEN.params]
    robot.model = "kinematic"   # the PID sends torques: the robot refuses them at run time
    """
    study = load_study_file(write_study(tmp_path, extra))
    summary = run_study(study, progress=False)
    table = fapf_core.load_study(study.path)
    broken = table[table["scheme"] == "BROKEN"]
    assert summary.failed == len(broken) == 8
    assert (broken["status"] == "error").all()
    assert broken["error"].str.contains("needs wheel_speed commands").all()
    assert broken["traceback"].str.contains("Traceback").all()
    assert (table.loc[table["scheme"] != "BROKEN", "status"] == "ok").all()


def test_timeout_rows(tmp_path):
    path = write_study(tmp_path, limit=600.0)
    # episodes that never end early (a goal tolerance no robot meets, no stall) run 12,000
    # periods: longer than the timeout even alone, as each trial is retried after a timeout
    for name in ("a.toml", "b.toml"):
        scenario = tmp_path / name
        scenario.write_text(scenario.read_text().replace("tolerance = 0.2", "tolerance = 1e-6"))
    text = path.read_text().replace("max_batch = 32", "max_batch = 32\ntimeout = 0.05")
    path.write_text(text.replace("[output]", "[loop]\nstall_time = 1000.0\n\n[output]"))
    run_study(load_study_file(path), progress=False)
    table = fapf_core.load_study(path)
    assert (table["status"] == "timeout").all()
    assert table["error"].str.contains("timeout of 0.05 s").all()


# ---------------------------------------------------------------- status and report


def test_status_and_report(reference, capsys):
    folder, _ = reference
    path = folder / "study.toml"
    assert main(["study", "status", str(path)]) == 0
    out = capsys.readouterr().out
    assert "APF-PID" in out and "total" in out
    assert out.split("total")[1].split() == ["16", "0", "0", "0"]
    assert main(["study", "report", str(path)]) == 0
    report = (folder / "results" / "mini" / "report" / "report.md").read_text()
    assert "| scenario | scheme | robot.payload_mass | runs | success %" in report
    assert "![a](paths_a.png)" in report
    assert (folder / "results" / "mini" / "report" / "series_b.png").stat().st_size > 1000


def test_status_counts_pending(tmp_path, capsys):
    path = write_study(tmp_path)
    assert main(["study", "status", str(path)]) == 0
    assert capsys.readouterr().out.split("total")[1].split() == ["0", "0", "0", "16"]


TUNED = """
[schemes.TUNED-PID]
planner = "apf"
controller = "pid"
[schemes.TUNED-PID.tune]
params = ["controller.kp_velocity", "controller.kp_azimuth"]
scenarios = ["a"]
budget = 8
vary = { "robot.payload_mass" = [0.0, 50.0] }
settings = { swarm_size = 4 }
cap = 2.0
"""


def test_a_tuning_stage_feeds_its_tuned_parameters_to_the_trials(tmp_path, capsys):
    path = write_study(tmp_path, TUNED)
    assert main(["study", "run", str(path), "--quiet"]) == 0
    tuned_path = tmp_path / "results" / "mini" / "tuned" / "TUNED-PID.toml"
    tuned = load_params_file(tuned_path)
    gains = tuned["controller"]["params"]
    prov = tomllib.loads(tuned_path.read_text())["provenance"]
    assert prov["vary"] == {"robot.payload_mass": [0.0, 50.0]}  # tuned for both loads
    assert prov["objective"]["cap"] == 2.0
    table = fapf_core.load_study(path)
    rows = table[table.scheme == "TUNED-PID"]
    assert len(rows) == 8 and (rows.status == "ok").all()
    assert (rows["controller.kp_velocity"] == gains["kp_velocity"]).all()
    assert (rows["controller.kp_azimuth"] == gains["kp_azimuth"]).all()
    assert gains["kp_velocity"] != 6.0  # not the default: the best of a search
    capsys.readouterr()
    assert main(["study", "status", str(path)]) == 0  # reads the stage's file, no re-tuning
    assert "TUNED-PID" in capsys.readouterr().out
    assert main(["study", "report", str(path), "--no-rerun"]) == 0
    report = tmp_path / "results" / "mini" / "report"
    assert "![TUNED-PID](convergence_TUNED-PID.png)" in (report / "report.md").read_text()
    assert (report / "convergence_TUNED-PID.png").stat().st_size > 10_000


def test_a_tuning_stage_runs_on_the_studys_executor_with_the_same_result(tmp_path):
    """The stage's rollouts go to the executor the trials use (a pool, threads), not this
    process alone."""
    runs = {}
    for executor in ("inprocess", "pool", "threads"):
        path = write_study(tmp_path / executor, TUNED)
        args = ["study", "run", str(path), "--executor", executor, "--workers", "2", "--quiet"]
        assert main(args) == 0
        tuned = tmp_path / executor / "results" / "mini" / "tuned" / "TUNED-PID.toml"
        runs[executor] = tomllib.loads(tuned.read_text())
    where = {name: run["provenance"]["budget"]["executor"] for name, run in runs.items()}
    assert where == {
        "inprocess": {"name": "inprocess", "workers": 1},
        "pool": {"name": "pool", "workers": 2},
        "threads": {"name": "threads", "workers": 2},
    }
    for executor in ("pool", "threads"):
        for key in ("history", "best", "baseline"):
            assert runs[executor]["provenance"][key] == runs["inprocess"]["provenance"][key]
        assert runs[executor]["controller"] == runs["inprocess"]["controller"]


def test_dask_executor_joins_an_existing_cluster_by_address(tmp_path, reference):
    """--scheduler tcp://host:port: a cluster started elsewhere (here by the test) runs them."""
    from distributed import LocalCluster

    study = load_study_file(write_study(tmp_path))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://")
        summary = run_study(
            study, out=tmp_path / "remote", executor="dask", scheduler=address, progress=False
        )
    assert summary.ran == 16
    table = fapf_core.load_study(tmp_path / "remote")
    pd.testing.assert_frame_equal(comparable(table), comparable(reference[1]))


def test_a_sweep_of_a_batch_uniform_parameter_runs_in_separate_rollouts(tmp_path):
    """The fuzzy controller's output grid (steepness, resolution) is shared by its batch: a
    study sweeping them must not put two values in one rollout."""
    extra = """
    [schemes.FAPF-FC.sweep.grid]
    controller.resolution = [101, 201]
    """
    study = load_study_file(write_study(tmp_path, extra))
    summary = run_study(study, progress=False)
    table = fapf_core.load_study(study.path)
    fc = table[table["scheme"] == "FAPF-FC"]
    assert summary.failed == 0 and len(fc) == 16
    assert sorted(set(fc["controller.resolution"])) == [101, 201]
