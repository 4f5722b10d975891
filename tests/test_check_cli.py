"""`fapf check`, run for real on a distribution installed beside the built-ins."""

import os
import textwrap
from pathlib import Path

import pytest
from fapf_testing import ROOT, run_cli

PLUGINS = """
    from broken_plugins import GoToGoal, TooFast
    from fapf_plugins.controllers.pid import PIDController

    from fapf_core.hookspecs import hookimpl


    class PlannerTwin(GoToGoal):
        name = "twin"


    class ControllerTwin(PIDController):
        name = "twin"


    @hookimpl
    def fapf_planners():
        return [GoToGoal, TooFast, PlannerTwin]


    @hookimpl
    def fapf_controllers():
        return [ControllerTwin]
"""


@pytest.fixture
def broken(tmp_path, monkeypatch):
    """Distribution fapf-broken, found as pip leaves one (a .dist-info folder on the path): one
    planner over v_max, two that conform, and a controller with the name of one of them."""
    site = tmp_path / "site"
    info = site / "fapf_broken-0.1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fapf-broken\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[fapf]\nbroken = fapf_broken\n")
    (site / "fapf_broken.py").write_text(textwrap.dedent(PLUGINS))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(site), str(Path(__file__).parent)]))


def test_a_distribution_is_checked_plugin_by_plugin_with_the_reasons(broken):
    out = run_cli("check", "fapf-broken")
    assert out.returncode == 1, out.stderr
    lines = out.stdout.splitlines()
    assert "pass  planner.go_to_goal  (fapf-broken 0.1.0)" in lines
    assert "pass  controller.twin  (fapf-broken 0.1.0)" in lines
    failed = lines.index("FAIL  planner.too_fast  (fapf-broken 0.1.0)")
    assert lines[failed + 1] == (
        "      - plan() Reference.v = 50 exceeds ctx.spec.v_max = 0.5 "
        "(step 0, episode 0 of 3: seed 11, default parameters)"
    )
    assert lines[-1] == "3 of 4 plugins pass the conformance check"


def test_one_plugin_by_kind_and_name_or_by_a_name_only_it_has(broken):
    out = run_cli("check", "planner.go_to_goal")
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == [
        "pass  planner.go_to_goal  (fapf-broken 0.1.0)",
        "1 of 1 plugins pass the conformance check",
    ]
    out = run_cli("check", "too_fast")
    assert out.returncode == 1 and out.stdout.startswith("FAIL  planner.too_fast"), out.stderr


def test_an_unknown_or_ambiguous_name_exits_2_saying_what_there_is(broken):
    out = run_cli("check", "too_fats")
    assert out.returncode == 2 and out.stdout == ""
    assert "no distribution or plugin 'too_fats' (did you mean 'too_fast'?)" in out.stderr
    assert "distributions: fapf, fapf-broken" in out.stderr
    out = run_cli("check", "twin")
    assert out.returncode == 2
    assert "'twin' names 2 plugins (planner.twin, controller.twin); give one as KIND.NAME" in (
        out.stderr
    )


def test_a_scenario_source_is_checked_on_the_reference_given(monkeypatch):
    monkeypatch.setenv("FAPF_DATA", str(ROOT / "tests" / "data"))
    out = run_cli("check", "barn:0-1")
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.startswith("pass  scenario_source.barn  (fapf 0.1.0)")
    out = run_cli("check", "barn:7-12")  # the test copy has environments 0-9
    assert out.returncode == 1
    assert "- scenarios('7-12') raised ConfigError: barn: 10: no environment 10 in" in out.stdout
