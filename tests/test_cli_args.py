"""Bad command-line values are refused by name with exit 2, before anything runs or is
written, with a message that says what was expected."""

import pytest
from fapf_testing import ROOT

PAPER = str(ROOT / "studies" / "paper.toml")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "99999999999999999999999"], "is not a seed in [0, 2^63 - 1]"),
        (["--seed", "-1"], "is not a seed"),
        (["--batch", "0"], "--batch: 0: run at least 1 episode"),
        (["--batch", "100000000"], "at most 4096 episodes in one batch"),
        (["--dt", "0"], "--dt: 0: the control period is at least 0.0001 s"),
        (["--dt", "1e-9"], "the control period is at least 0.0001 s"),
        (["--dt", "inf"], "--dt: inf: the control period must be a finite number"),
        (["--dt", "nan"], "--dt: nan: the control period must be a finite number"),
        (["--dt", "fast"], "'fast' is not a number of seconds"),
    ],
)
def test_bad_numbers_are_refused_by_option(cli, args, message):
    out = cli("run", "ushape", *args)
    assert out.returncode == 2
    assert message in out.stderr and "Traceback" not in out.stderr


@pytest.mark.parametrize(
    ("option", "name", "message"),
    [
        ("--plot", "map.jpg", "unknown file type; write .png, .pdf, .svg"),
        ("--animate", "run.avi", "unknown file type; write .gif, .mp4"),
        ("--trajectory", "t.csv", "unknown file type; write .parquet"),
        ("--plot", "missing/map.png", "folder missing does not exist"),
        ("--plot", ".", "unknown file type"),
    ],
)
def test_output_paths_are_checked_before_the_episode_runs(cli, tmp_path, option, name, message):
    out = cli(
        "run", "ushape", "--trajectory", str(tmp_path / "ok.parquet"), option, name, cwd=tmp_path
    )
    assert out.returncode == 2
    assert f"{option}: {name}: {message}" in out.stderr
    assert not (tmp_path / "ok.parquet").exists()  # nothing written, not even the good one


def test_two_outputs_to_one_file_are_refused(cli, tmp_path):
    target = str(tmp_path / "t.parquet")
    out = cli("run", "ushape", "--trajectory", target, "--frames", target)
    assert out.returncode == 2 and "also written by --trajectory" in out.stderr


def test_too_many_periods_for_the_scenario_are_refused(cli, tmp_path):
    long = tmp_path / "long.toml"
    long.write_text(
        'name = "long"\nbounds = [0, 0, 10, 10]\ntime_limit = 1000.0\n'
        "[start]\npose = [1, 1, 0]\n[goal]\nposition = [9, 9]\n"
    )
    out = cli("run", str(long), "--dt", "0.0001")
    assert out.returncode == 2
    assert "--dt: 0.0001: scenario long: 1000 s at dt = 0.0001 s is 1e+07 periods" in out.stderr


def test_a_study_out_that_is_a_file_is_refused(cli, tmp_path):
    (tmp_path / "taken").write_text("not a folder")
    out = cli("study", "run", PAPER, "--out", str(tmp_path / "taken"))
    assert out.returncode == 2
    assert "--out: " in out.stderr and "is a file; give a folder" in out.stderr
    assert (tmp_path / "taken").read_text() == "not a folder"


def test_params_refuses_a_file_that_is_not_a_parameter_file(cli):
    out = cli("run", "ushape", "--params", PAPER)
    assert out.returncode == 2
    assert f"{PAPER}: not a parameter file: it holds study" in out.stderr
