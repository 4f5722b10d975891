"""Studies: expand a study file into trials, run them on an executor, store tidy Parquet tables.

Public entry points: `load_study_file` (validate and expand), `run_study`, and for notebooks
`load_study` / `load_trajectories` / `load_frames` (also exported from `fapf_core`).
"""

from typing import Any

_LAZY = {
    "RUN_COLUMNS": ("store", "RUN_COLUMNS"),
    "load_frames": ("store", "load_frames"),
    "load_study": ("store", "load_study"),
    "load_trajectories": ("store", "load_trajectories"),
    "Study": ("expand", "Study"),
    "load_study_file": ("expand", "load_study"),
    "RunSummary": ("runner", "RunSummary"),
    "run_study": ("runner", "run_study"),
}


def __getattr__(name: str) -> Any:
    """Import the runner and the store (pandas) only when used: `import fapf_core` and the
    plugin registry (which needs this package's base classes) stay light."""
    if name not in _LAZY:
        raise AttributeError(name)
    from importlib import import_module

    module, attr = _LAZY[name]
    return getattr(import_module(f"{__name__}.{module}"), attr)


__all__ = [
    "RUN_COLUMNS",
    "RunSummary",
    "Study",
    "load_frames",
    "load_study",
    "load_study_file",
    "load_trajectories",
    "run_study",
]
