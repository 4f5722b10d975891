"""studies/barn.toml as shipped, on two BARN maps (test copies): success, collisions, BARN score,
per scheme and sensor layout (five or nine IR rays)."""

from __future__ import annotations

import json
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
    header = "| scheme | robot.ir_angles | runs | success % | collision % | BARN score |"
    section = report[report.index(header) :].split("\n\n")[0].splitlines()
    cells = [[cell.strip() for cell in row.split("|")[1:4]] for row in section[2:]]
    schemes = ["APF-PID", "FAPF-PID", "FAPF-FC"]
    assert [c[0] for c in cells] == schemes * 2  # one summary per sensor layout
    assert [len(json.loads(c[1])) for c in cells] == [5] * 3 + [9] * 3
    assert cells[0][1] == "[0, -0.785, -1.57, 0.785, 1.57]"  # swept lists read short
    assert all(c[2] == "2" for c in cells)  # two maps each, not pooled over the layouts
