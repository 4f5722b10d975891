"""Plugins that kill, exit or hang inside a study, and a runner killed under its workers: the
study still ends with a row for every trial, and only the guilty trial is an error."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from test_study import write_study

import fapf_core

#: a third-party planner (a real entry point) that misbehaves in its first plan() call when an
#: episode's `crash` parameter asks: 1 os._exit, 2 segfault, 3 sys.exit, 4 hang
SABOTEUR = """
import ctypes, os, sys, time
from fapf_core.hookspecs import hookimpl
from fapf_core.params import param
from fapf_plugins.planners.apf import ModifiedAPF, ModifiedAPFParams

class Params(ModifiedAPFParams):
    crash: float = param(0.0, lo=0, hi=4, description="how to misbehave (0: not)")

class Saboteur(ModifiedAPF):
    name = "saboteur"
    summary = "misbehaves on purpose"
    Params = Params

    def plan(self, obs):
        how = int(self.p.crash.max())
        if how == 1:
            os._exit(7)
        if how == 2:
            ctypes.string_at(0)
        if how == 3:
            sys.exit(3)
        if how == 4:
            time.sleep(30)
        return super().plan(obs)

@hookimpl
def fapf_planners():
    return [Saboteur]
"""


@pytest.fixture
def saboteur(tmp_path_factory) -> dict[str, str]:
    """The environment of a `fapf` process with the saboteur distribution installed."""
    root = tmp_path_factory.mktemp("site")
    info = root / "fapf_saboteur-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fapf-saboteur\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[fapf]\nplugin = fapf_saboteur\n")
    (root / "fapf_saboteur.py").write_text(textwrap.dedent(SABOTEUR))
    return {**os.environ, "PYTHONPATH": str(root), "MPLBACKEND": "Agg"}


def _study(folder: Path, crash: float, executor: str, timeout: str = "") -> Path:
    """The test study plus a scheme whose trials batch a misbehaving episode with good ones."""
    extra = f"""
    [schemes.SAB]
    planner = "saboteur"
    controller = "pid"
    [schemes.SAB.sweep.grid]
    planner.crash = [0.0, {crash}]
    """
    path = write_study(folder, extra)
    text = path.read_text().replace('name = "inprocess"', f'name = "{executor}"')
    path.write_text(text.replace("max_batch = 32", f"max_batch = 32\n{timeout}"))
    return path


def _run(path: Path, env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("fapf")
    return subprocess.run(
        [str(exe), "study", "run", str(path), "--quiet", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


def _sab(path: Path):
    table = fapf_core.load_study(path)
    return table, table[table["scheme"] == "SAB"]


@pytest.mark.parametrize("crash", [1.0, 2.0])
def test_a_plugin_that_kills_its_pool_worker_costs_only_its_own_trials(tmp_path, saboteur, crash):
    path = _study(tmp_path, crash, "pool")
    proc = _run(path, saboteur, "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    table, sab = _sab(path)
    assert len(table) == 32 and table["trial_id"].is_unique
    guilty = sab["planner.crash"] == crash
    assert (sab.loc[guilty, "status"] == "error").all() and guilty.sum() == 8
    assert sab.loc[guilty, "error"].str.contains("WorkerDied: a worker process died").all()
    assert (table.loc[table["scheme"] != "SAB", "status"] == "ok").all()
    assert (sab.loc[~guilty, "status"] == "ok").all()


def test_sys_exit_in_a_plugin_is_an_error_row_not_the_end_of_the_study(tmp_path, saboteur):
    path = _study(tmp_path, 3.0, "inprocess")
    proc = _run(path, saboteur)
    assert proc.returncode == 0, proc.stderr
    _, sab = _sab(path)
    guilty = sab["planner.crash"] == 3.0
    assert (sab.loc[guilty, "error"] == "SystemExit: 3").all()
    assert (sab.loc[~guilty, "status"] == "ok").all()


def test_a_runner_killed_in_process_is_named_by_the_next_run(tmp_path, saboteur):
    path = _study(tmp_path, 1.0, "inprocess")
    first = _run(path, saboteur)
    assert first.returncode == 7
    second = _run(path, saboteur)
    assert "the previous run died while running SAB / " in second.stderr
    assert "seed 0" in second.stderr


def test_a_hanging_trial_times_out_alone_and_its_batch_mates_are_retried(tmp_path, saboteur):
    path = _study(tmp_path, 4.0, "inprocess", timeout="timeout = 3")
    proc = _run(path, saboteur)
    assert proc.returncode == 0, proc.stderr
    _, sab = _sab(path)
    guilty = sab["planner.crash"] == 4.0
    assert (sab.loc[guilty, "status"] == "timeout").all()
    assert (sab.loc[~guilty, "status"] == "ok").all()


def _children(pid: int) -> list[int]:
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def test_pool_workers_exit_when_their_runner_is_killed(tmp_path, saboteur):
    path = _study(tmp_path, 4.0, "pool")  # a hanging trial keeps a worker busy
    exe = Path(sys.executable).with_name("fapf")
    runner = subprocess.Popen(
        [str(exe), "study", "run", str(path), "--quiet", "--workers", "2"],
        env=saboteur,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    while len(_children(runner.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    workers = _children(runner.pid)
    assert len(workers) >= 2, "the pool did not start"
    os.kill(runner.pid, signal.SIGKILL)  # the runner only: its workers are orphaned
    runner.wait(timeout=10)
    deadline = time.monotonic() + 10
    while any(Path(f"/proc/{w}").exists() for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    alive = [w for w in workers if Path(f"/proc/{w}/stat").exists()]
    zombies = [w for w in alive if Path(f"/proc/{w}/stat").read_text().split()[2] == "Z"]
    assert set(alive) <= set(zombies), f"orphaned workers still running: {alive}"
