"""A third-party plugin for real: pip-install examples/fapf-vortex, list it, run an episode."""

import subprocess
import sys

import pytest
from fapf_testing import ROOT, run_cli

PACKAGE = ROOT / "examples" / "fapf-vortex"


@pytest.fixture(scope="module")
def installed():
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run(
        [*pip, "install", "--no-deps", "--no-build-isolation", str(PACKAGE)],
        check=True,
        timeout=300,
    )
    yield
    subprocess.run([*pip, "uninstall", "-y", "fapf-vortex"], check=True, timeout=300)


def test_installed_plugin_is_listed_with_its_distribution(installed):
    out = run_cli("plugins", "--kind", "planner")
    assert out.returncode == 0, out.stderr
    line = next(l for l in out.stdout.splitlines() if l.startswith("planner         vortex"))
    assert "fapf-vortex 0.1.0" in line and "Vortex APF" in line
    assert "eta" in out.stdout and "[0.01, 10] m^3/s^2 tunable" in out.stdout


def test_an_episode_runs_with_the_installed_plugin_and_it_conforms(installed, tmp_path):
    out = run_cli("run", "fig13a", "--planner", "vortex", "--plot", str(tmp_path / "v.png"))
    assert out.returncode == 0, out.stderr
    assert "planner vortex" in out.stdout
    assert "goal" in out.stdout  # circulation escapes the saddle the APFs stall on
    assert (tmp_path / "v.png").stat().st_size > 20_000
    check = subprocess.run(
        [
            sys.executable,
            "-c",
            "from fapf_core.registry import get_plugin\n"
            "from fapf_core.conformance import check_plugin\n"
            "check_plugin('planner', get_plugin('planner', 'vortex'))\nprint('conforms')",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert check.returncode == 0 and "conforms" in check.stdout, check.stderr
