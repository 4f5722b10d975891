"""BARN (Perille et al., SSRR 2020): 30 x 30 occupancy grids of 0.15 m cells, a 4.5 m field.

Reference ``barn:<index or range>``, e.g. ``barn:0-149``.  Coordinates follow the dataset's
README (Gazebo frame): cell [r, c] is centred at x = -4.425 + 0.15 r, y = 5.175 + 0.15 c; the
robot starts at (-2.25, 3.0) facing +y in the entrance corridor (walled on three sides) and the
goal is (-2.25, 13.0), reached within 1 m in 100 s without collision (the BARN Challenge rule).
Obstacle cylinders (radius 0.075 m) are drawn as their 0.15 m grid cells, slightly larger.

The BARN score of a run is success * t_opt / clip(t, 2 t_opt, 8 t_opt), t_opt = L / (2 m/s),
L the length of start -> reference path cells -> goal.  A robot slower than 1 m/s cannot
score more than t_opt / t, whatever its planner.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fapf_core.errors import ConfigError
from fapf_core.params import Params, param
from fapf_core.scenario import Scenario, parse_scenario
from fapf_core.study.sources import ScenarioSource, parse_range

if TYPE_CHECKING:
    import pandas as pd

CELL = 0.15  # m
START = (-2.25, 3.0, 1.57)
GOAL = (-2.25, 13.0)
COUNT = 150  # environments 0..149 are in the copy we ship against


class BarnParams(Params):
    path: str = param("", description="BARN folder (default: $FAPF_DATA/barn)")
    goal_tolerance: float = param(1.0, lo=0.05, hi=3, unit="m", description="success radius")
    time_limit: float = param(100.0, lo=1, hi=1000, unit="s", description="episode limit")


def grid_rows(grid: np.ndarray) -> list[str]:
    """BARN grid [r, c] (r along x, c along y) to text rows, top (largest y) first."""
    return [
        "".join("#" if grid[r, c] else "." for r in range(grid.shape[0]))
        for c in reversed(range(grid.shape[1]))
    ]


def build(index: int, grid: np.ndarray, params: BarnParams) -> Scenario:
    """The scenario of one BARN environment."""
    data = {
        "name": f"barn_{index}",
        "description": f"BARN environment {index} (30 x 30 cells of 0.15 m)",
        "provenance": "BARN dataset (Perille et al. 2020); grid derived from the world file",
        "bounds": [-5.5, -0.5, 1.0, 14.5],
        "time_limit": params.time_limit,
        "start": {"pose": list(START)},
        "goal": {"position": list(GOAL), "tolerance": params.goal_tolerance},
        "grid": {"origin": [-4.5, 5.1], "resolution": CELL, "rows": grid_rows(grid)},
        "walls": [  # the entrance corridor's containment walls (rows of cylinders)
            {"start": [-4.5, 0.075], "end": [0.0, 0.075], "thickness": CELL},
            {"start": [-4.425, 0.15], "end": [-4.425, 5.1], "thickness": CELL},
            {"start": [-0.075, 0.15], "end": [-0.075, 5.1], "thickness": CELL},
        ],
    }
    return parse_scenario(data, f"barn:{index}")


@cache
def _path_length(folder: str, index: int) -> float:
    cells = np.load(Path(folder) / "path_files" / f"path_{index}.npy").astype(float)
    points = np.column_stack((CELL * cells[:, 0] - 4.575, CELL * cells[:, 1] + 5.075))
    points = np.vstack((START[:2], points, GOAL))
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


class BarnSource(ScenarioSource):
    name = "barn"
    summary = "BARN benchmark maps (barn:0-149): 4.5 m fields of 0.15 m cells"
    Params = BarnParams

    def folder(self) -> Path:
        folder = self.data_path(self.params.path, "barn")
        if not (folder / "grid_files_derived").is_dir():
            raise ConfigError(
                "barn", "path", f"no BARN data at {folder} (set [sources.barn] path or FAPF_DATA)"
            )
        return folder

    def scenarios(self, spec: str) -> list[tuple[str, Scenario]]:
        folder = self.folder()
        out = []
        for index in parse_range(spec, "barn"):
            file = folder / "grid_files_derived" / f"grid_{index}.npy"
            if not file.exists():
                raise ConfigError("barn", str(index), f"no environment {index} in {folder}")
            out.append((f"barn:{index}", build(index, np.load(file), self.params)))
        return out

    @classmethod
    def scores(cls, rows: pd.DataFrame, params: BarnParams, base: Path) -> pd.Series:
        """The BARN score of each row (its scenario label is barn:N)."""
        folder = str(cls(params, base).folder())
        index = rows["scenario"].str.removeprefix("barn:").astype(int)
        t_opt = index.map(lambda i: _path_length(folder, i) / 2.0)
        clipped = np.clip(rows["time"].astype(float), 2 * t_opt, 8 * t_opt)
        return rows["success"].astype(float) * t_opt / clipped

    @classmethod
    def summarise(cls, rows: pd.DataFrame, params: BarnParams, base: Path) -> pd.DataFrame:
        """Per scheme: environments, success and collision rates and the mean BARN score."""
        import pandas as pd  # imported when a report is made: fapf starts faster

        rows = rows[rows["status"] == "ok"].assign(score=cls.scores(rows, params, base))
        groups = rows.groupby("scheme", sort=False)
        return pd.DataFrame(
            {
                "runs": groups.size(),
                "success %": 100 * groups["success"].mean(),
                "collision %": 100 * groups["collisions"].apply(lambda s: (s > 0).mean()),
                "BARN score": groups["score"].mean(),
            }
        ).reset_index()
