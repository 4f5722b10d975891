"""studies/analysis.ipynb runs top to bottom (a real Jupyter kernel) on a small study."""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbclient import NotebookClient
from test_study import write_study

from fapf_core.study import load_study_file, run_study

NOTEBOOK = Path(__file__).resolve().parents[1] / "studies" / "analysis.ipynb"


def test_analysis_notebook_executes(tmp_path, monkeypatch):
    path = write_study(tmp_path)
    run_study(load_study_file(path), progress=False)
    monkeypatch.setenv("FAPF_STUDY", str(path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(
        notebook,
        timeout=120,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    ).execute()
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert "16 trials, 16 ok" in "".join(o.get("text", "") for o in outputs)
    assert (tmp_path / "comparison.png").stat().st_size > 1000
