"""Stopping a study: SIGKILL resumes to the uninterrupted rows; Ctrl-C keeps what is done, and
in a tuning stage keeps its half-finished search out of the trials."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
from test_study import TUNED, comparable, write_study
from test_tune import _wait_for

import fapf_core
from fapf_core.cli import main
from fapf_core.study import load_study_file, run_study


def _start(path: Path) -> subprocess.Popen:
    exe = Path(sys.executable).with_name("fapf")
    args = [str(exe), "study", "run", str(path), "--executor", "pool", "--workers", "2", "--quiet"]
    return subprocess.Popen(
        args, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )


def _parts(folder: Path) -> list[Path]:
    return sorted(folder.glob("part-*.parquet")) if folder.is_dir() else []


def test_sigkill_then_resume_gives_the_uninterrupted_table(tmp_path):
    path = write_study(tmp_path / "killed", max_batch=1)
    trials_dir = tmp_path / "killed" / "results" / "mini" / "trials"
    proc = _start(path)
    deadline = time.monotonic() + 120
    while len(_parts(trials_dir)) < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the runner and its pool workers, no cleanup at all
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    (trials_dir / ".tmp-half-written.parquet").write_bytes(b"PAR1 truncated")  # as if mid-write
    for part in _parts(trials_dir):
        pq.read_table(part)  # every committed part is complete
    partial = fapf_core.load_study(path)
    assert 3 <= len(partial) < 16, "kill came too late to test a resume"

    summary = run_study(load_study_file(path), executor="inprocess", progress=False)
    assert summary.skipped == len(partial) and summary.ran == 16 - len(partial)
    resumed = fapf_core.load_study(path)
    assert resumed["trial_id"].is_unique and len(resumed) == 16

    reference = write_study(tmp_path / "whole", max_batch=1)
    run_study(load_study_file(reference), executor="inprocess", progress=False)
    pd.testing.assert_frame_equal(comparable(resumed), comparable(fapf_core.load_study(reference)))
    again = run_study(load_study_file(path), executor="inprocess", progress=False)
    assert again.ran == 0 and again.skipped == 16


def test_ctrl_c_stops_cleanly_and_keeps_what_is_done(tmp_path):
    path = write_study(tmp_path, max_batch=1)
    trials_dir = tmp_path / "results" / "mini" / "trials"
    proc = _start(path)
    deadline = time.monotonic() + 120
    while len(_parts(trials_dir)) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C in a terminal reaches the whole process group
    out, err = proc.communicate(timeout=60)
    assert b"interrupted" in out, err.decode()
    assert b"Traceback" not in err
    kept = fapf_core.load_study(path)
    assert 2 <= len(kept) < 16 and (kept["status"] == "ok").all()
    summary = run_study(load_study_file(path), executor="inprocess", progress=False)
    assert summary.skipped == len(kept) and len(fapf_core.load_study(path)) == 16


def test_ctrl_c_in_a_tuning_stage_stops_the_study_and_keeps_its_file_aside(tmp_path, capsys):
    """The half-finished search must not feed the trials: no stage file, no trial, exit 130."""
    endless = TUNED.replace("budget = 8", "budget = 40000")
    path = write_study(tmp_path, endless)
    exe = Path(sys.executable).with_name("fapf")
    args = [str(exe), "study", "run", str(path), "--executor", "inprocess"]
    with subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        bar = _wait_for(proc.stderr, "best=", timeout=60)  # a batch was scored
        assert "tune TUNED-PID" in bar  # the stage's bar names its scheme
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()
    assert b"interrupted in the tuning stage of TUNED-PID" in out
    assert b"Traceback" not in err
    tuned = tmp_path / "results" / "mini" / "tuned"
    assert not (tuned / "TUNED-PID.toml").exists()
    kept = tomllib.loads((tuned / "TUNED-PID.interrupted.toml").read_text())["provenance"]
    assert kept["budget"]["reason"] == "interrupted"
    assert not _parts(tmp_path / "results" / "mini" / "trials")
    assert main(["study", "status", str(path)]) == 2  # names the stage and the kept file
    assert "TUNED-PID.tune: the tuning stage was interrupted" in capsys.readouterr().err

    path.write_text(path.read_text().replace("budget = 40000", "budget = 8"))
    assert main(["study", "run", str(path), "--executor", "inprocess", "--quiet"]) == 0
    again = tomllib.loads((tuned / "TUNED-PID.toml").read_text())["provenance"]
    assert again["budget"]["reason"] == "budget"  # tuned again, whole
    assert not (tuned / "TUNED-PID.interrupted.toml").exists()  # superseded
    assert len(fapf_core.load_study(path)) == 24
