"""Study files that used to pass, hang or crash: each is exit 2 naming the file and the field,
and nothing is written."""

from __future__ import annotations

import pytest
from test_study import write_study

from fapf_core.cli import main

#: (text replaced in the test study, its replacement, key named, reason given)
CASES = [
    ('name = "mini"', 'name = "../escape"', "study.name", "not a safe name"),
    ('name = "mini"', 'name = "a/b"', "study.name", "not a safe name"),
    ("[schemes.APF-PID]", '[schemes."../../x"]', "schemes", "'../../x' is not a safe name"),
    ("seeds = [0, 1]", "seeds = [0, 9223372036854775808]", "study.seeds[1]", "less than"),
    ("seeds = [0, 1]", "replicates = 99999999999999999999", "study.replicates", "less than"),
    ("trajectories = true", 'trajectories = "yes"', "output.trajectories", "valid boolean"),
    ("max_batch = 32", "max_batch = 32\ntimeout = inf", "executor.timeout", "finite"),
    ("max_batch = 32", "max_batch = 100000000", "executor.max_batch", "less than"),
    ("max_batch = 32", "max_batch = 32\nworkers = 100000", "executor.workers", "less than"),
    ("[output]", "[loop]\ndt = inf\n[output]", "loop.dt", "finite"),
    ("[output]", "[loop]\ndt = 1e-9\n[output]", "loop.dt", "greater than or equal to 0.0001"),
    ("[output]", "[loop]\nstall_progress = inf\n[output]", "loop.stall_progress", "finite"),
    (
        "[sweep.grid]",
        "[sweep.grid]\n"
        + "".join(f"planner.{k} = [{', '.join(['0.5'] * 60)}]\n" for k in ("zeta", "eta", "d0"))
        + "controller.kp_velocity = ["
        + ", ".join(["1.0"] * 60)
        + "]\n",
        "schemes.APF-PID",
        "at most 100,000",
    ),
]


@pytest.mark.parametrize(("old", "new", "key", "reason"), CASES)
def test_a_bad_study_is_refused_by_name_before_anything_is_written(
    tmp_path, capsys, old, new, key, reason
):
    path = write_study(tmp_path)
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    assert main(["study", "run", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {key}" in err and reason in err, err
    assert not (tmp_path / "results").exists()


def test_an_episode_of_too_many_periods_is_refused(tmp_path, capsys):
    path = write_study(tmp_path, limit=500.0)  # 500 s at dt = 1e-4 s: 5 million periods
    path.write_text(path.read_text().replace("[output]", "[loop]\ndt = 0.0001\n[output]"))
    assert main(["study", "run", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: loop.dt: scenario a: 500 s at dt = 0.0001 s is 5e+06 periods" in err
    assert "at most 2,000,000" in err
    assert not (tmp_path / "results").exists()


def test_deeply_nested_toml_is_refused_not_a_traceback(tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text("x = " + "[" * 3000 + "]" * 3000 + "\n")
    assert main(["study", "run", str(path)]) == 2
    assert f"{path}: not valid TOML: nested too deeply" in capsys.readouterr().err


def test_a_scheduler_address_in_a_study_file_needs_the_callers_consent(tmp_path, capsys):
    path = write_study(tmp_path)
    text = path.read_text().replace('name = "inprocess"', 'name = "dask"')
    path.write_text(text.replace("[executor]", '[executor]\nscheduler = "tcp://127.0.0.1:9"'))
    assert main(["study", "run", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: executor.scheduler: a study file does not make fapf connect" in err
    assert "--allow-scheduler-from-file" in err
    assert main(["study", "run", str(path), "--allow-scheduler-from-file"]) == 2
    err = capsys.readouterr().err
    assert "--scheduler: tcp://127.0.0.1:9: no Dask scheduler answers there" in err


SCHEME = '[schemes.X]\nplanner = "apf"\ncontroller = "pid"\n'
TUNE = SCHEME + '[schemes.X.tune]\nparams = ["controller.{name}"]\noptimizer = "{optimizer}"\n'


@pytest.mark.parametrize(
    ("extra", "key", "reason"),
    [
        (SCHEME + 'params_file = "nope.toml"\n', "schemes.X.params_file", "file not found"),
        (
            SCHEME + 'params_file = "study.toml"\n',
            "schemes.X.params_file",
            "not a parameter file: it holds study, output, executor",
        ),
        (
            TUNE.format(name="kp_velocity", optimizer="psoo"),
            "schemes.X.tune.optimizer",
            "unknown optimizer 'psoo' (did you mean 'pso'?)",
        ),
        (
            TUNE.format(name="kp_v", optimizer="pso"),
            "schemes.X.tune.params",
            "unknown parameter 'kp_v'",
        ),
    ],
)
def test_files_and_names_a_scheme_refers_to_are_checked_with_the_key(
    tmp_path, capsys, extra, key, reason
):
    path = write_study(tmp_path, extra)
    assert main(["study", "run", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {key}: " in err and reason in err, err
    assert not (tmp_path / "results").exists()
