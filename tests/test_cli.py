"""The `fapf` command, run as a user runs it."""

import pandas as pd
import pytest
from fapf_testing import ROOT


def test_run_prints_metrics_and_writes_plot_animation_and_table(cli, tmp_path):
    png, gif, table = tmp_path / "g.png", tmp_path / "g.gif", tmp_path / "g.parquet"
    out = cli(
        "run",
        "gnron",
        "--set",
        "planner.knowledge=map",
        "--plot",
        str(png),
        "--animate",
        str(gif),
        "--trajectory",
        str(table),
    )
    assert out.returncode == 0, out.stderr
    assert "scenario gnron" in out.stdout and " goal " in out.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 30_000
    assert gif.read_bytes()[:6] == b"GIF89a"
    frame = pd.read_parquet(table)
    assert {"episode", "t", "x", "y", "x_odom", "v_ref"} <= set(frame.columns) and len(frame) > 100


def test_plugins_lists_kind_name_distribution_summary_and_parameters(cli):
    out = cli("plugins")
    assert out.returncode == 0
    assert "planner         mapf         fapf 0.1.0  Modified APF" in out.stdout
    assert "zeta               = 2.0        [0.05, 10] 1/s^2 tunable" in out.stdout
    assert "robot           sim" in out.stdout and "controller      pid" in out.stdout


def test_params_file_and_batch(cli, tmp_path):
    params = tmp_path / "p.toml"
    params.write_text('[planner]\nname = "mapf"\n[planner.params]\nknowledge = "map"\n')
    out = cli("run", "gnron", "--params", str(params), "--batch", "2")
    assert out.returncode == 0, out.stderr
    assert out.stdout.count(" goal ") == 2


def test_run_takes_a_scenario_source_reference(cli, monkeypatch):
    """`fapf run barn:0`: a source's scenario, with the source's default settings (its data
    under $FAPF_DATA), as a study's `scenarios = ["barn:0"]` would give it."""
    monkeypatch.setenv("FAPF_DATA", str(ROOT / "tests" / "data"))
    out = cli("run", "barn:0", "--planner", "fapf")
    assert out.returncode == 0, out.stderr
    assert "scenario barn_0" in out.stdout


def test_warnings_print_as_one_line(cli, tmp_path):
    crowded = tmp_path / "crowded.toml"
    crowded.write_text(
        'name = "crowded"\nbounds = [-2, -2, 8, 2]\ntime_limit = 5.0\n'
        "[start]\npose = [0, 0, 0]\n[goal]\nposition = [6, 0]\n"
        "[[circles]]\ncenter = [0.4, 0]\nradius = 0.2\n"
    )
    out = cli("run", str(crowded))
    assert out.returncode == 0, out.stderr
    assert out.stderr.startswith("fapf: warning: crowded: 1 of 1 episodes start in contact")
    assert "UserWarning" not in out.stderr and len(out.stderr.splitlines()) == 1


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "nowhere"], "unknown scenario 'nowhere'"),
        (["run", "bran:3"], "did you mean 'barn:…'"),
        (["run", "barn:0-1"], "names 2 scenarios; give one"),
        (["run", "barn:x"], "expected an index or range"),
        (["run", "gnron", "--planner", "mapff"], "did you mean 'mapf'"),
        (["run", "gnron", "--set", "planner.zeta"], "expected ROLE.NAME=VALUE"),
        (["run", "gnron", "--set", "plannr.zeta=1"], "did you mean 'planner'"),
        (["run", "gnron", "--set", "planner.zeta=99"], "outside the allowed range [0.05, 10.0]"),
        (["run", "gnron", "--set", "robot.mas=3"], "did you mean 'mass'"),
        (["run", "gnron", "--batch", "0"], "--batch: 0: run at least 1 episode"),
        (["run", "gnron", "--dt", "fast"], "'fast' is not a number of seconds"),
        (["run", "gnron", "--params", "missing.toml"], "missing.toml: file not found"),
        (["run", "gnron", "--frames", "f.parquet"], "robot 'sim' keeps no frame log"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_arguments_exit_2_with_a_clear_message(cli, tmp_path, monkeypatch, args, message):
    monkeypatch.setenv("FAPF_DATA", str(ROOT / "tests" / "data"))  # the BARN maps 0 and 1
    out = cli(*args, cwd=tmp_path)
    assert out.returncode == 2
    assert message in out.stderr
    assert not any(tmp_path.iterdir())  # nothing written
