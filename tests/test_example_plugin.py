"""Third-party plugins for real: pip-install the example packages, list them, run and check them."""

import subprocess
import sys

import pytest
from fapf_testing import ROOT, run_cli

EXAMPLES = {
    "fapf-vortex": ROOT / "examples" / "fapf-vortex",
    "fapf-smc": ROOT / "examples" / "fapf-smc",
}


def tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.fixture(scope="module")
def installed():
    """Both examples installed as a user installs them: `pip install DIR`, not editable."""
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    before = {name: tree(folder) for name, folder in EXAMPLES.items()}
    for folder in EXAMPLES.values():
        subprocess.run([*pip, "install", "--no-deps", str(folder)], check=True, timeout=300)
    yield before
    subprocess.run([*pip, "uninstall", "-y", *EXAMPLES], check=True, timeout=300)


def test_installing_leaves_the_source_trees_as_they_were(installed):
    for name, folder in EXAMPLES.items():
        assert tree(folder) == installed[name], name  # no build/, no *.egg-info
        assert not any(p.name == "build" or p.suffix == ".egg-info" for p in folder.rglob("*"))


def test_installed_plugins_are_listed_with_their_distribution(installed):
    out = run_cli("plugins")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    vortex = next(l for l in lines if l.startswith("planner         vortex"))
    assert "fapf-vortex 0.1.0" in vortex and "Vortex APF" in vortex
    assert "[0.01, 10] m^3/s^2 tunable" in out.stdout
    smc = next(l for l in lines if l.startswith("controller      smc"))
    assert "fapf-smc 0.1.0" in smc and "Sliding-mode" in smc
    assert "    lam                = 2.0        [0.1, 20] 1/s tunable  heading surface slope" in (
        lines
    )


def test_episodes_run_with_the_installed_plugins(installed, tmp_path):
    out = run_cli("run", "fig13a", "--planner", "vortex", "--plot", str(tmp_path / "v.png"))
    assert out.returncode == 0, out.stderr
    assert "planner vortex" in out.stdout
    assert "goal" in out.stdout  # circulation escapes the saddle the APFs stall on
    assert (tmp_path / "v.png").stat().st_size > 20_000
    out = run_cli("run", "fig13a", "--planner", "fapf", "--controller", "smc")
    assert out.returncode == 0, out.stderr
    assert "controller smc" in out.stdout and "goal" in out.stdout


def test_the_installed_plugins_conform(installed):
    for name, count in (("fapf-vortex", 1), ("fapf-smc", 2)):
        out = run_cli("check", name)
        assert out.returncode == 0, out.stdout + out.stderr
        assert out.stdout.endswith(f"{count} of {count} plugins pass the conformance check\n")


COMPILED_SMC = """
import numpy as np
from fapf_core.build import make
from fapf_core.episode import LoopSettings, run_episode
from fapf_core.scenario import load_scenario

runs = {}
for name in ("smc", "smc_jit"):
    robot = make("robot", "sim", [{"ir_noise_std": 0.02}] * 3, seed=[1, 2, 3])
    planner = make("planner", "fapf", [{}] * 3, seed=[1, 2, 3])
    controller = make("controller", name, [{"lam": 3.0}, {}, {"phi_v": 0.5}])
    ctx = robot.reset(load_scenario("ushape"), 0.05)
    controller.reset(ctx)
    print(name, "compiled" if controller.compiled(robot.sense()) else "python")
    runs[name] = run_episode(load_scenario("ushape"), robot, planner, controller,
                             LoopSettings(record=False, max_time=10.0))
for key in ("distance", "mse_azimuth"):
    print(key, np.max(np.abs(runs["smc"].metrics[key] - runs["smc_jit"].metrics[key])))
"""


def test_the_compiled_example_controller_runs_in_the_compiled_loop(installed):
    """The example of how an author gets the built-ins' speed: the same law as the numpy SMC,
    and a kernel for fapf's compiled loop."""
    out = subprocess.run(
        [sys.executable, "-c", COMPILED_SMC], capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr
    lines = dict(line.split(" ", 1) for line in out.stdout.splitlines())
    assert lines["smc"] == "python" and lines["smc_jit"] == "compiled"
    # the same law, its heading error wrapped another way: equal to rounding over 200 periods
    assert float(lines["distance"]) < 1e-6 and float(lines["mse_azimuth"]) < 1e-6


def test_the_controller_refuses_a_robot_it_cannot_drive(installed):
    out = run_cli("run", "fig13a", "--controller", "smc", "--set", "robot.model=kinematic")
    assert out.returncode == 2
    assert "smc sends wheel torques; this robot accepts wheel_speed commands" in out.stderr
