"""Studies: expand a study file into trials, run them on an executor, store tidy Parquet tables.

Public entry points: `load_study_file` (validate and expand), `run_study`, and for notebooks
`load_study` / `load_trajectories` (also exported from `fapf_core`).
"""

from .expand import Study
from .expand import load_study as load_study_file
from .runner import RunSummary, run_study
from .store import RUN_COLUMNS, load_study, load_trajectories

__all__ = [
    "RUN_COLUMNS",
    "RunSummary",
    "Study",
    "load_study",
    "load_study_file",
    "load_trajectories",
    "run_study",
]
