"""MovingAI 2-D grid maps (Sturtevant's benchmarks) with seeded start/goal pairs.

Reference ``movingai:<map>:<n>``, e.g. ``movingai:maze-32-32-2:5`` for five pairs on
maps/maze-32-32-2.map.  Cells become `cell_size` metre squares ('.', 'G', 'S' passable;
everything else blocked).  Start and goal are drawn (seeded) from free cells (with free
neighbours where the map has such cells), in one 4-connected region, at least
`min_distance` cells apart; the
time limit grows with the grid path length between them.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

import numpy as np

from fapf_core.errors import ConfigError
from fapf_core.params import Params, param
from fapf_core.scenario import Scenario, parse_scenario
from fapf_core.study.sources import ScenarioSource

PASSABLE = set(".GS")


class MovingAIParams(Params):
    path: str = param("", description="MovingAI folder (default: $FAPF_DATA/movingai)")
    cell_size: float = param(0.5, lo=0.05, hi=10, unit="m", description="side of one grid cell")
    seed: int = param(0, lo=0, hi=2**31, description="seed of the start/goal draw")
    min_distance: int = param(10, lo=1, hi=10_000, description="cells between start and goal")
    goal_tolerance: float = param(0.3, lo=0.01, hi=5, unit="m", description="success radius")
    seconds_per_metre: float = param(8.0, lo=0.1, hi=1000, unit="s/m", description="time budget")


def read_map(path: Path) -> list[str]:
    """The map's rows (top first), '#' blocked and '.' free."""
    lines = path.read_text().splitlines()
    start = lines.index("map") + 1
    return ["".join("." if ch in PASSABLE else "#" for ch in row) for row in lines[start:] if row]


def distances(rows: list[str], start: tuple[int, int]) -> np.ndarray:
    """4-connected BFS distance (cells) from `start` (row, col); -1 where unreachable."""
    h, w = len(rows), len(rows[0])
    dist = np.full((h, w), -1)
    dist[start] = 0
    queue = deque([start])
    while queue:
        r, c = queue.popleft()
        for nr, nc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            if 0 <= nr < h and 0 <= nc < w and rows[nr][nc] == "." and dist[nr, nc] < 0:
                dist[nr, nc] = dist[r, c] + 1
                queue.append((nr, nc))
    return dist


def roomy_cells(rows: list[str]) -> np.ndarray:
    """Free cells (row, col) with all eight neighbours free (room to start and stop), or,
    on maps with no such cell (narrow mazes), every free cell."""
    free = np.array([[ch == "." for ch in row] for row in rows])
    padded = np.pad(free, 1, constant_values=False)
    ok = np.ones_like(free)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            ok &= padded[1 + dr : 1 + dr + free.shape[0], 1 + dc : 1 + dc + free.shape[1]]
    return np.argwhere(ok) if ok.any() else np.argwhere(free)


class MovingAISource(ScenarioSource):
    name = "movingai"
    summary = "MovingAI grid maps (movingai:<map>:<n>) with seeded start/goal pairs"
    Params = MovingAIParams

    def scenarios(self, spec: str) -> list[tuple[str, Scenario]]:
        name, _, count = spec.partition(":")
        folder = self.data_path(self.params.path, "movingai") / "maps"
        file = folder / f"{name}.map"
        if not file.exists():
            known = sorted(p.stem for p in folder.glob("*.map")) if folder.is_dir() else []
            raise ConfigError(
                "movingai", name, f"no such map in {folder}; maps: {', '.join(known)}"
            )
        try:
            n = int(count or 1)
        except ValueError:
            raise ConfigError("movingai", spec, "expected movingai:<map>:<count>") from None
        rows = read_map(file)
        rng = np.random.default_rng([self.params.seed, n])
        return [(f"movingai:{name}:{i}", self._pair(name, i, rows, rng)) for i in range(n)]

    def _pair(self, name: str, i: int, rows: list[str], rng: np.random.Generator) -> Scenario:
        cells = roomy_cells(rows)
        for _ in range(1000):
            start, goal = (
                tuple(int(v) for v in cells[k]) for k in rng.integers(len(cells), size=2)
            )
            steps = int(distances(rows, start)[goal])  # type: ignore[index]
            if steps >= self.params.min_distance:
                return self._scenario(name, i, rows, start, goal, steps)  # type: ignore[arg-type]
        raise ConfigError("movingai", name, "found no start/goal pair far enough apart")

    def _scenario(
        self,
        name: str,
        i: int,
        rows: list[str],
        start: tuple[int, int],
        goal: tuple[int, int],
        steps: int,
    ) -> Scenario:
        cs, h = self.params.cell_size, len(rows)
        point = lambda rc: ((rc[1] + 0.5) * cs, (h - 1 - rc[0] + 0.5) * cs)  # noqa: E731
        (sx, sy), (gx, gy) = point(start), point(goal)
        data = {
            "name": f"{name}_{i}",
            "description": f"MovingAI map {name}, start/goal pair {i} (seed {self.params.seed})",
            "provenance": "Moving AI Lab grid benchmark map; start and goal drawn by fapf",
            "bounds": [0.0, 0.0, len(rows[0]) * cs, h * cs],
            "time_limit": 30.0 + self.params.seconds_per_metre * steps * cs,
            "start": {"pose": [sx, sy, float(np.arctan2(gy - sy, gx - sx))]},
            "goal": {"position": [gx, gy], "tolerance": self.params.goal_tolerance},
            "grid": {"origin": [0.0, 0.0], "resolution": cs, "rows": rows},
        }
        return parse_scenario(data, f"movingai:{name}:{i}")
