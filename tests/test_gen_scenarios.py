"""The `gen` scenario source: seeded families of generated worlds (crossing traffic, traps,
corridors, BARN-style clutter), checked with the simulator's own geometry (World)."""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fapf_plugins.scenarios.gen import FAMILIES
from fapf_testing import clearance, episode, run_cli

from fapf_core.episode import REASONS
from fapf_core.errors import ConfigError
from fapf_core.study.expand import load_study
from fapf_core.study.sources import resolve_scenarios
from fapf_core.world import World

FOOTPRINT, MARGIN = 0.3, 0.1  # the source's defaults
STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def worlds(ref: str, settings: dict | None = None) -> list:
    """(label, scenario) pairs of one reference, as a study file would give them."""
    return resolve_scenarios([ref], {"gen": settings} if settings else {}, Path("."), "study.toml")


def digest(scenario) -> str:
    return hashlib.sha256(scenario.model_dump_json().encode()).hexdigest()[:16]


def number(pattern: str, text: str) -> float:
    """The number a description gives in `pattern`'s group."""
    found = re.search(pattern, text)
    assert found, (pattern, text)
    return float(found[1])


def passable(sc, step: float) -> bool:
    """Whether a robot of the footprint can drive from start to goal: a 4-connected walk, from
    the start, over a lattice of points `step` apart whose clearance is at least footprint +
    step / 2 (so the whole segment between two neighbours clears the footprint; equality, up
    to rounding, counts), to within `step` of the goal.  Explored wave by wave."""
    world, start = World.from_scenario(sc), np.array(sc.start.pose[:2])
    lo, hi = np.array(sc.bounds[:2]), np.array(sc.bounds[2:])
    seen, wave = {(0, 0)}, [(0, 0)]
    while wave:
        new = {(i + di, j + dj) for i, j in wave for di, dj in STEPS} - seen
        seen |= new
        cells = list(new)
        points = start + step * np.array(cells).reshape(-1, 2)
        ok = np.zeros(len(points), dtype=bool)
        box = np.logical_and(points > lo, points < hi).all(axis=1)
        ok[box] = clearance(world, points[box], 0.0) >= FOOTPRINT + step / 2 - 1e-9
        if (np.linalg.norm(points[ok] - sc.goal.position, axis=1) <= step).any():
            return True
        wave = [cell for cell, free in zip(cells, ok, strict=True) if free]
    return False


def test_a_world_depends_on_the_seed_the_family_and_its_index_only():
    (label, five), *_ = worlds("gen:trap:5")
    assert label == "gen:trap:5" and five.name == "gen_trap_5"
    assert worlds("gen:trap:0-9")[5] == ("gen:trap:5", five)  # whatever range names it
    assert worlds("gen:trap:5")[0][1] == five
    assert worlds("gen:trap:6")[0][1] != five
    assert worlds("gen:trap:5", {"seed": 1})[0][1] != five
    assert worlds("gen:corridor:5")[0][1].walls != five.walls


def test_worlds_are_the_same_in_a_fresh_process():
    """Another interpreter (another hash seed) draws the very same worlds."""
    code = (
        "import hashlib, pathlib; from fapf_core.study.sources import resolve_scenarios as r\n"
        "for f in ('crossing', 'trap', 'corridor', 'clutter'):\n"
        "    s = r([f'gen:{f}:7'], {}, pathlib.Path('.'), 'x')[0][1]\n"
        "    print(hashlib.sha256(s.model_dump_json().encode()).hexdigest()[:16])\n"
    )
    env = {**os.environ, "PYTHONHASHSEED": "123"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [digest(worlds(f"gen:{f}:7")[0][1]) for f in FAMILIES]


PINNED = {  # world 0 of each family with the default settings
    "crossing": "2356fdc436cb8f38",
    "trap": "f7b0c5369cd5c7dd",
    "corridor": "ab78c152a2164a3c",
    "clutter": "895c3c211b367cf5",
}


def test_worlds_are_the_ones_pinned_here():
    """The same worlds on every machine.  A family changed on purpose changes its worlds, and
    with them the trial ids of every study that uses them: update the digests and say so."""
    assert {family: digest(worlds(f"gen:{family}:0")[0][1]) for family in FAMILIES} == PINNED


@pytest.mark.parametrize("family", list(FAMILIES))
def test_every_world_is_valid_with_room_at_start_and_goal(family):
    found = worlds(f"gen:{family}:0-199")
    assert len({digest(sc) for _, sc in found}) == 200  # all different
    for label, sc in found:
        world = World.from_scenario(sc)
        points = np.array([sc.start.pose[:2], sc.goal.position])
        times = np.linspace(0, sc.time_limit, 60) if sc.moving else [0.0]
        room = min(clearance(world, points, t).min() for t in times)
        assert room >= FOOTPRINT + MARGIN - 1e-6, (label, room)
        x0, y0, x1, y1 = sc.bounds
        inside = (points > np.array([x0, y0]) + FOOTPRINT) & (
            points < np.array([x1, y1]) - FOOTPRINT
        )
        assert inside.all(), label
        assert np.hypot(*(points[1] - points[0])) > 2.0, label


def test_clutter_leaves_a_path_for_the_footprint_even_when_dense():
    dense = worlds("gen:clutter:0-15", {"clutter": {"fill": [0.3, 0.35]}})
    default = worlds("gen:clutter:0-3")
    carved = [number(r"(\d+) cells carved", sc.description) for _, sc in dense]
    filled = [number(r"([\d.]+) of the field filled", sc.description) for _, sc in dense]
    assert sum(c > 0 for c in carved) >= 4 and np.mean(filled) > 0.25  # carved, still dense
    for label, sc in dense + default:
        rows = sc.grid.rows
        assert set(rows[0]) == set(rows[-1]) == {"#"} and {r[0] for r in rows} == {"#"}, label
        assert passable(sc, sc.grid.resolution), label


def _positions(path, times):
    """A mover's positions (T, 2) at `times`."""
    return np.column_stack([np.interp(times, path.times, path.points[:, i]) for i in (0, 1)])


def _line_frame(sc, points):
    """Points in the start-goal frame: distance along the line and signed offset from it."""
    start, goal = np.array(sc.start.pose[:2]), np.array(sc.goal.position)
    along = (goal - start) / np.linalg.norm(goal - start)
    rel = points - start
    return rel @ along, rel @ np.array([-along[1], along[0]]), np.linalg.norm(goal - start)


def test_crossing_obstacles_cross_the_start_goal_segment_within_the_time_limit():
    speeds = []
    for label, sc in worlds("gen:crossing:0-199"):
        world = World.from_scenario(sc)
        times = np.arange(0, sc.time_limit, 0.05)
        assert 1 <= len(world.movers) <= 3, label
        for _, path in world.movers:
            s, d, length = _line_frame(sc, _positions(path, times))
            flips = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
            assert any(0 < s[i] < length for i in flips), label
        speeds += [m.motion.speed for m in sc.moving]
    assert min(speeds) < 0.2 and max(speeds) > 0.6  # slower and faster than the robot


def test_crossing_obstacles_meet_a_robot_driving_the_line_on_time():
    """With no timing spread, each obstacle is where a robot driving the straight line at
    `robot_speed` is, at one moment: traffic that cannot be ignored."""
    speed = 0.45
    for label, sc in worlds("gen:crossing:0-49", {"crossing": {"timing": 0.0}}):
        world = World.from_scenario(sc)
        times = np.arange(0, sc.time_limit, 0.02)
        for _, path in world.movers:
            s, d, length = _line_frame(sc, _positions(path, times))
            gap = np.hypot(s - np.minimum(speed * times, length), d)
            assert gap.min() < 0.05, (label, gap.min())


def test_traps_of_each_shape_stand_in_the_way_from_a_start_inside_or_in_front():
    found = worlds("gen:trap:0-59")
    kinds = {sc.description[0] for _, sc in found}
    inside = ["start inside" in sc.description for _, sc in found]
    assert kinds == {"U", "V", "L"} and 10 < sum(inside) < 50
    for (label, sc), pocket in zip(found, inside, strict=True):
        start, goal = np.array(sc.start.pose[:2]), np.array(sc.goal.position)
        world = World.from_scenario(sc)
        way = start + np.linspace(0, 1, 400)[:, None] * (goal - start)
        assert clearance(world, way, 0.0).min() < FOOTPRINT, label  # no straight way through
        bearing = np.arctan2(*(goal - start)[::-1])
        cos, sin = np.array([[np.cos(bearing)]]), np.array([[np.sin(bearing)]])
        hit = world.scan(start[None], cos, sin, 0.0)[0][0, 0]
        assert not pocket or hit < np.linalg.norm(goal - start), label  # walled in
    for _, sc in found[:15]:
        assert passable(sc, 0.1)


def test_corridors_turn_have_doorways_and_let_the_robot_through():
    narrow = {"door": [0.75, 0.8], "doors": [1, 2]}  # the test's lattice resolves 0.75 m
    found = worlds("gen:corridor:0-5", {"corridor": narrow})
    assert sum("no doorway" not in sc.description for _, sc in found) >= 3
    assert sum("straight" not in sc.description for _, sc in found) >= 3
    for label, sc in found:
        assert passable(sc, 0.05), label


@pytest.mark.parametrize(
    ("ref", "settings", "message"),
    [
        ("gen:crossing:0", {"crossing": {"speed": [0.9, 0.2]}}, r"crossing\.speed.*low <= high"),
        ("gen:crossing:0", {"crossing": {"sped": [0.1, 1]}}, r"crossing\.sped.*'speed'"),
        ("gen:crossing:0", {"crosing": {}}, r"'crosing' \(did you mean 'crossing'"),
        ("gen:crossing:0", {"footprint": 5}, r"'footprint' = 5 is outside.*\[0.01, 2\] m"),
        ("gen:crossing:0", {"crossing": {"modes": ["loop"]}}, r"crossing\.modes.*'bounce'"),
        ("gen:trap:0", {"trap": {"kinds": ["O"]}}, r"trap\.kinds.*'U', 'V' or 'L'"),
        ("gen:corridor:0", {"corridor": {"door": [0.5, 1]}}, r"corridor: door: .*0.7 m"),
        ("gen:clutter:0", {"clutter": {"width": 4}}, r"clutter: width: .*narrower"),
        ("gen:crosing:0", None, r"unknown family \(did you mean 'crossing'"),
        ("gen:crossing", None, r"expected gen:crossing:<index or range>"),
        ("gen:crossing:x", None, r"expected an index or range"),
    ],
)
def test_bad_settings_and_references_name_the_field(ref, settings, message):
    with pytest.raises(ConfigError, match=message) as info:
        worlds(ref, settings)
    assert "sources.gen" in str(info.value) or ref in str(info.value)


def test_a_study_file_takes_gen_references_and_family_tables(tmp_path):
    (tmp_path / "gen.toml").write_text(
        "[study]\nname = 'gen'\nscenarios = ['gen:crossing:0-2', 'gen:clutter:4']\n"
        "seeds = [0]\n\n[sources.gen]\nseed = 3\n\n[sources.gen.crossing]\ncount = [2, 2]\n\n"
        "[schemes.a]\nplanner = 'mapf'\ncontroller = 'pid'\n"
    )
    study = load_study(tmp_path / "gen.toml")
    labels = [label for label, _ in study.scenarios]
    assert labels == ["gen:crossing:0", "gen:crossing:1", "gen:crossing:2", "gen:clutter:4"]
    assert all(len(sc.moving) == 2 for _, sc in study.scenarios[:3])
    assert study.scenarios[3][1] == worlds("gen:clutter:4", {"seed": 3})[0][1]
    assert len(study.trials) == 4


def test_fapf_scenarios_lists_every_family_with_its_settings():
    out = run_cli("scenarios")
    assert out.returncode == 0, out.stderr
    assert re.search(r"^gen +generated worlds gen:<family>", out.stdout, re.M)
    for family in FAMILIES:
        assert f"[{family}]  gen:{family}:N" in out.stdout
    assert re.search(r"crossing\.speed += \(0\.1, 0\.75\) \[0\.01, 5\] m/s", out.stdout)


def test_fapf_run_takes_a_generated_world():
    out = run_cli("run", "gen:trap:3", "--planner", "fapf")
    assert out.returncode == 0, out.stderr
    assert "scenario gen_trap_3: robot sim, planner fapf" in out.stdout


@pytest.mark.parametrize("family", list(FAMILIES))
def test_a_short_episode_runs_on_a_world_of_each_family(family):
    sc = worlds(f"gen:{family}:1")[0][1].model_copy(update={"time_limit": 4.0})
    result = episode(sc, "fapf", "pid")
    row = result.metrics_frame().iloc[0]
    assert row["reason"] in REASONS and result.end_step[0] > 20  # no collision at the start
    assert row["distance"] > 0.5
