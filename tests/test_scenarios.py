"""Scenario files: every built-in loads; bad files name the file, the key and the reason."""

import numpy as np
import pytest
from fapf_testing import clearance

from fapf_core.errors import ConfigError
from fapf_core.scenario import builtin_scenarios, load_scenario
from fapf_core.world import World

PAPER = {"fig13a", "gnron", "ushape", "static_moving", "moving_target", "maze"}
GOOD = """
name = "t"
bounds = [0, 0, 10, 10]
[start]
pose = [1, 1, 0]
[goal]
position = [9, 9]
"""


def test_the_paper_scenarios_ship_and_say_where_their_layout_comes_from():
    assert set(builtin_scenarios()) >= PAPER
    for name in PAPER:
        sc = load_scenario(name)
        assert sc.provenance, name
        assert np.allclose(sc.start.pose[:2], (0, 0))


@pytest.mark.parametrize(
    ("text", "key", "reason"),
    [
        (GOOD.replace("[goal]\nposition = [9, 9]", ""), "goal", "missing"),
        (
            GOOD + "[[circles]]\ncentre = [1, 2]\nradius = 1\n",
            "circles[0].centre",
            "did you mean 'center'",
        ),
        (
            GOOD + "[[circles]]\ncenter = [1, 2]\nradius = -1\n",
            "circles[0].radius",
            "greater than 0",
        ),
        (GOOD.replace("[0, 0, 10, 10]", "[10, 0, 0, 10]"), "", "xmin < xmax"),
        (
            GOOD + '[[moving]]\nradius = 1\n[moving.motion]\nkind = "waypoints"\nspeed = 1\n',
            "moving[0].motion",
            "at least 2 waypoints",
        ),
        ('time_limit = "long"\n' + GOOD, "time_limit", "valid number"),
        (GOOD + "time_limit = 5\n", "goal.time_limit", "did you mean 'time_limit'"),
        ("name = ", "", "not valid TOML"),
        # values that would make an obstacle vanish or a world degenerate
        (GOOD + "[[circles]]\ncenter = [nan, 2]\nradius = 1\n", "circles[0].center", "finite"),
        (GOOD + "[[circles]]\ncenter = [1, 2]\nradius = inf\n", "circles[0].radius", "finite"),
        ("time_limit = inf\n" + GOOD, "time_limit", "finite"),
        (
            GOOD + "[[polygons]]\nvertices = [[2, 2], [4, 4], [4, 2], [2, 4]]\n",
            "polygons[0]",
            "edges 0 and 2 cross",
        ),
        (
            GOOD + "[[polygons]]\nvertices = [[2, 2], [3, 3], [4, 4]]\n",
            "polygons[0]",
            "no area",
        ),
        (GOOD.replace("[1, 1, 0]", "[-1, 1, 0]"), "", "start.pose (-1, 1) lies outside"),
        (GOOD.replace("[9, 9]", "[9, 19]"), "", "goal (9, 19) lies outside"),
        (
            GOOD + "[[circles]]\ncenter = [9, 8.5]\nradius = 1\n",
            "",
            "goal (9.0, 9.0) lies inside circles[0]",
        ),
        (
            GOOD + "[[walls]]\nstart = [8, 9]\nend = [10, 9]\nthickness = 0.4\n",
            "",
            "inside walls[0]",
        ),
        (GOOD + "[[walls]]\nstart = [3, 3]\nend = [3, 3]\n", "walls[0]", "needs a length"),
        (
            GOOD + '[grid]\nresolution = 1\nrows = ["#.", "#x"]\n',
            "grid",
            "row 1 has 'x'",
        ),
        (GOOD + '[grid]\nresolution = 1\nrows = ["#.", "#"]\n', "grid", "rows differ"),
        (
            GOOD + f"[grid]\nresolution = 0.01\nrows = {['.' * 1000] * 1000}\n",
            "grid",
            "1000 x 1000 cells; at most 262,144",
        ),
        (
            GOOD + '[grid]\norigin = [9, 9]\nresolution = 1\nrows = ["#"]\n',
            "",
            "inside an occupied grid cell",
        ),
        (
            GOOD + '[[moving]]\nradius = 1\nstart = [5, 5]\n[moving.motion]\nkind = "random_walk"'
            "\nspeed = 1\nbox = [10, 0, 0, 10]\n",
            "moving[0].motion",
            "xmin < xmax",
        ),
    ],
)
def test_bad_scenario_file_names_file_key_and_reason(tmp_path, text, key, reason):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    message = str(err.value)
    assert str(path) in message and key in message and reason in message


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ConfigError, match="did you mean 'ushape'"):
        load_scenario("ushap")


def test_grid_and_walls_become_closed_obstacles():
    world = World.from_scenario(load_scenario("maze"))
    assert len(world.segments) > 40
    inside_wall = np.array([[7.5, 13.5]])  # a '#' cell of the maze
    free = np.array([[0.0, 0.0]])
    assert clearance(world, inside_wall)[0] < 0
    assert clearance(world, free)[0] > 0.5
    ushape = World.from_scenario(load_scenario("ushape"))
    assert len(ushape.polygons) == 3 and len(ushape.segments) == 12


def test_moving_obstacles_and_goal_follow_their_motion():
    world = World.from_scenario(load_scenario("static_moving"))
    a, b = world.circles_at(0.0), world.circles_at(10.0)
    assert len(a) == len(world.circles) + 2
    moved = np.linalg.norm(a[-2, :2] - b[-2, :2])
    assert moved == pytest.approx(0.2 * 10.0, rel=1e-6)  # 0.2 m/s along its first leg
    target = World.from_scenario(load_scenario("moving_target"))
    g0, g1 = target.goal_at(0.0), target.goal_at(30.0)
    assert np.allclose(g0, (0, 16)) and not np.allclose(g0, g1)
    again = World.from_scenario(load_scenario("moving_target"))
    assert np.array_equal(again.goal_at(30.0), g1)  # seeded random walk
