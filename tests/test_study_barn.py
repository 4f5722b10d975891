"""studies/barn.toml as shipped, on two BARN maps (test copies): success, collisions, BARN score."""

from __future__ import annotations

from pathlib import Path

from fapf_testing import ROOT

from fapf_core.cli import main


def test_barn_study_reports_success_collisions_and_score_per_scheme(tmp_path: Path):
    text = (ROOT / "studies" / "barn.toml").read_text()
    assert 'scenarios = ["barn:0-149"]' in text
    text = text.replace('scenarios = ["barn:0-149"]', 'scenarios = ["barn:0-1"]')
    text = text.replace(
        "[sources.barn]\n", f'[sources.barn]\npath = "{ROOT / "tests/data/barn"}"\n'
    )
    study = tmp_path / "barn.toml"
    study.write_text(text)
    assert main(["study", "run", str(study), "--quiet"]) == 0
    # the study keeps no trajectories: the report re-runs one trial per scheme and map to draw
    assert main(["study", "report", str(study)]) == 0
    folder = tmp_path / "results" / "barn" / "report"
    report = (folder / "report.md").read_text()
    drawn = sorted(p.name for p in folder.glob("paths_*.png"))
    assert len(drawn) == 2 and all(f"({name})" in report for name in drawn)  # linked
    header = "| scheme | runs | success % | collision % | BARN score |"
    section = report[report.index(header) :].split("\n\n")[0].splitlines()
    assert [row.split("|")[1].strip() for row in section[2:]] == ["APF-PID", "FAPF-PID", "FAPF-FC"]
    assert all(row.split("|")[2].strip() == "2" for row in section[2:])  # two maps each
