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
    for name in EXAMPLES:
        out = run_cli("check", name)
        assert out.returncode == 0, out.stdout + out.stderr
        assert out.stdout.endswith("1 of 1 plugins pass the conformance check\n")


def test_the_controller_refuses_a_robot_it_cannot_drive(installed):
    out = run_cli("run", "fig13a", "--controller", "smc", "--set", "robot.model=kinematic")
    assert out.returncode == 2
    assert "smc sends wheel torques; this robot accepts wheel_speed commands" in out.stderr
