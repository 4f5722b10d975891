"""BARN and MovingAI scenario sources, read from real copies of the datasets (tests/data)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fapf_plugins.scenarios.barn import BarnSource, _path_length
from fapf_testing import clearance

from fapf_core.errors import ConfigError
from fapf_core.registry import get_registry
from fapf_core.study.sources import default_data_root, resolve_scenarios
from fapf_core.world import World

DATA = Path(__file__).parent / "data"


@pytest.fixture(autouse=True)
def data_root(monkeypatch):
    """Point the sources at the test copies (unmodified subsets of the datasets)."""
    monkeypatch.setenv("FAPF_DATA", str(DATA))
    assert default_data_root() == DATA


def resolve(refs, settings=None, base=Path(".")):
    return resolve_scenarios(refs, settings or {}, base, "study.toml")


def test_sources_are_registered():
    assert {"barn", "movingai"} <= set(get_registry().names("scenario_source"))


def test_barn_grid_start_goal_and_walls_follow_the_dataset():
    (label, sc), *rest = resolve(["barn:0-2"])
    assert label == "barn:0" and len(rest) == 2
    grid = np.load(DATA / "barn" / "grid_files_derived" / "grid_0.npy")
    rows = sc.grid.rows
    assert len(rows) == 30 and all(len(r) == 30 for r in rows)
    for r, c in [(0, 0), (5, 2), (12, 20), (29, 29)]:  # cell [r, c] -> text row 29-c, column r
        assert (rows[29 - c][r] == "#") == bool(grid[r, c])
    assert sc.start.pose == (-2.25, 3.0, 1.57) and sc.goal.position == (-2.25, 13.0)
    assert sc.goal.tolerance == 1.0 and sc.time_limit == 100.0
    world = World.from_scenario(sc)
    free = [(r, c) for r in range(30) for c in range(30) if not grid[r, c]]
    r, c = free[len(free) // 2]
    centre = np.array([[-4.425 + 0.15 * r, 5.175 + 0.15 * c]])
    assert clearance(world, centre)[0] > 0  # a free cell's centre is free in the world
    blocked = np.array([[-4.425 + 0.15 * 0, 5.175 + 0.15 * 10]])  # row 0 is a side wall
    assert clearance(world, blocked)[0] <= 0
    assert clearance(world, np.array([[-2.25, 0.05]]))[0] <= 0  # the corridor's back wall


def test_barn_score_follows_the_challenge_formula():
    params = BarnSource.Params()
    t_opt = _path_length(str(DATA / "barn"), 0) / 2
    assert 4.5 < 2 * t_opt < 15  # start -> path -> goal is about 10 m
    rows = pd.DataFrame(
        {
            "scenario": ["barn:0"] * 4,
            "success": [True, True, True, False],
            "time": [t_opt, 4 * t_opt, 20 * t_opt, t_opt],
        }
    )
    scores = BarnSource.scores(rows, params, Path("."))
    np.testing.assert_allclose(scores, [0.5, 0.25, 0.125, 0.0])


def test_data_path_from_env_and_from_the_study(tmp_path, monkeypatch):
    copy = tmp_path / "data" / "barn"
    for sub in ("grid_files_derived", "path_files"):
        (copy / sub).mkdir(parents=True)
        name = "grid_7.npy" if sub == "grid_files_derived" else "path_7.npy"
        shutil.copy(DATA / "barn" / sub / name, copy / sub / name)
    monkeypatch.setenv("FAPF_DATA", str(tmp_path / "data"))
    assert [label for label, _ in resolve(["barn:7"])] == ["barn:7"]
    with pytest.raises(ConfigError, match=r"study.scenarios\[0\].*no environment 8"):
        resolve(["barn:8"])
    monkeypatch.setenv("FAPF_DATA", str(tmp_path / "nowhere"))
    assert resolve(["barn:7"], {"barn": {"path": "data/barn"}}, base=tmp_path)[0][0] == "barn:7"
    with pytest.raises(ConfigError, match="set \\[sources.barn\\] path or FAPF_DATA"):
        resolve(["barn:7"])


def test_movingai_pairs_are_seeded_free_and_connected():
    first = resolve(["movingai:maze-32-32-2:3"])
    again = resolve(["movingai:maze-32-32-2:3"])
    assert [s.start for _, s in first] == [s.start for _, s in again]
    other = resolve(["movingai:maze-32-32-2:3"], {"movingai": {"seed": 1}})
    assert [s.start for _, s in first] != [s.start for _, s in other]
    label, sc = first[0]
    assert label == "movingai:maze-32-32-2:0" and sc.bounds == (0.0, 0.0, 16.0, 16.0)
    world = World.from_scenario(sc)
    points = np.array([sc.start.pose[:2], sc.goal.position])
    assert (clearance(world, points) > 0).all()
    assert np.linalg.norm(points[1] - points[0]) >= 0.5  # at least min_distance cells of path


def test_movingai_and_unknown_source_errors():
    with pytest.raises(ConfigError, match="no such map.*maze-32-32-2"):
        resolve(["movingai:maze-99:1"])
    with pytest.raises(ConfigError, match="sources.barnn: unknown scenario source.*'barn'"):
        resolve(["fig13a"], {"barnn": {}})
