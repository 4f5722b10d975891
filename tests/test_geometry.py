"""Ray casting, clearance and nearest points against every obstacle kind: hand-computable
layouts, and worlds of hundreds of segments against testing every segment."""

import os
from pathlib import Path

import numpy as np
import pytest
from fapf_testing import clearance

from fapf_core.scenario import load_scenario, parse_scenario
from fapf_core.world import World

NOTHING = np.zeros((1, 0))


def world_of(**shapes):
    sc = {"name": "g", "bounds": [-10, -10, 10, 10], "start": {"pose": [0, 0, 0]}}
    return World.from_scenario(parse_scenario({**sc, "goal": {"position": [5, 5]}, **shapes}, "g"))


def wall(x1, y1, x2, y2):
    return {"start": [x1, y1], "end": [x2, y2]}


def cast(world, origin, angles, t=0.0):
    angles = np.atleast_2d(angles)
    return world.scan(np.atleast_2d(origin), np.cos(angles), np.sin(angles), t)[0]


def test_ray_hits_circle_segment_and_misses():
    world = world_of(circles=[{"center": [5, 0], "radius": 1}], walls=[wall(-1, 3, 1, 3)])
    ranges = cast(world, [0.0, 0.0], [0.0, np.pi / 2, np.pi, -np.pi / 2])
    assert ranges[0, 0] == pytest.approx(4.0)
    assert ranges[0, 1] == pytest.approx(3.0)
    assert np.isinf(ranges[0, 2]) and np.isinf(ranges[0, 3])


def test_ray_through_a_shared_polygon_corner_still_hits():
    world = world_of(walls=[wall(1, -1, 1, 1), wall(1, 1, 3, 1)])
    assert cast(world, [0.0, 0.0], [np.pi / 4])[0, 0] == pytest.approx(np.sqrt(2))


def test_ray_starting_inside_a_circle_reads_zero():
    world = world_of(circles=[{"center": [5, 0], "radius": 1}])
    assert cast(world, [5.0, 0.0], [0.3])[0, 0] == 0.0


def test_circles_beyond_max_range_are_not_cast():
    world = world_of(circles=[{"center": [5, 0], "radius": 1}])
    near, far = (
        world.scan(np.zeros((1, 2)), np.ones((1, 1)), np.zeros((1, 1)), 0.0, r)[0]
        for r in (4.0, 3.9)
    )
    assert near[0, 0] == 4.0 and np.isinf(far[0, 0])


def test_batched_scan_equals_one_at_a_time():
    rng = np.random.default_rng(1)
    circles = [
        {"center": c.tolist(), "radius": float(r)}
        for c, r in zip(rng.uniform(-5, 5, (10, 2)), rng.uniform(0.2, 1, 10), strict=True)
    ]
    world = world_of(circles=circles, walls=[wall(*s) for s in rng.uniform(-5, 5, (6, 4))])
    origins, angles = rng.uniform(-5, 5, (16, 2)), rng.uniform(-np.pi, np.pi, (16, 5))
    batch = world.scan(origins, np.cos(angles), np.sin(angles), 0.0)
    for b in range(16):
        one = world.scan(
            origins[b : b + 1], np.cos(angles[b : b + 1]), np.sin(angles[b : b + 1]), 0.0
        )
        assert np.array_equal(batch[0][b], one[0][0]) and batch[1][b] == one[1][0]


def test_queries_refuse_arrays_of_the_wrong_shape():
    world = world_of()
    with pytest.raises(
        ValueError, match=r"need origin \(B, 2\) and cos, sin \(B, K\); got \(3, 2\), \(2, 5\)"
    ):
        world.scan(np.zeros((3, 2)), np.zeros((2, 5)), np.zeros((2, 5)), 0.0)
    with pytest.raises(ValueError, match=r"need points \(B, 2\), got \(3,\)"):
        world.nearest_obstacles(np.zeros(3), 0.0)


def test_world_clearance_and_nearest_point_per_obstacle():
    world = world_of(
        circles=[{"center": [3, 0], "radius": 1}],
        polygons=[{"vertices": [[-1, 2], [1, 2], [1, 4], [-1, 4]]}],
    )
    points = np.array([[0.0, 0.0], [0.0, 3.0]])
    clear = clearance(world, points)
    assert clear[0] == pytest.approx(2.0)  # circle surface at x=2, box at y=2
    assert clear[1] < 0  # inside the box
    dist, nearest = world.nearest_obstacles(points[:1], 0.0)
    assert dist.shape == (1, 2)
    assert np.allclose(nearest[0, 0], [2.0, 0.0]) and np.allclose(nearest[0, 1], [0.0, 2.0])


def test_inside_polygons_agrees_with_matplotlib_on_concave_and_overlapping_shapes():
    from matplotlib.path import Path as MplPath

    polygons = [
        np.array([[0, 0], [4, 0], [4, 4], [3, 4], [3, 1], [1, 1], [1, 4], [0, 4]], float),  # a U
        np.array([[2, 2], [6, 2], [6, 5], [2, 5]], float),  # overlaps the U's right arm
        np.array([[-3, -3], [-1, -3], [-2, -1]], float),
    ]
    points = np.random.default_rng(3).uniform(-4, 7, (4000, 2))
    expected = np.zeros(len(points), bool)
    for poly in polygons:
        expected |= MplPath(poly).contains_points(points)
    world = world_of(polygons=[{"vertices": p.tolist()} for p in polygons])
    inside = clearance(world, points) < 0
    assert inside.sum() > 500  # the sample does reach inside
    assert np.array_equal(inside, expected)
    assert (clearance(world_of(), points) == np.inf).all()


# --- worlds of many segments: the cells each query visits give what testing all gives ---


def every_segment_hit(origin, cos, sin, segments):
    """The first crossing (B, K) along each ray, every segment tested (the reference)."""
    ax = (segments[:, 0] - origin[:, 0:1])[:, None, :]
    ay = (segments[:, 1] - origin[:, 1:2])[:, None, :]
    sx, sy = segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]
    dx, dy = cos[..., None], sin[..., None]
    denom = dx * sy - dy * sx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ax * sy - ay * sx) / denom
        u = (ax * dy - ay * dx) / denom
    ok = (t >= 0) & (u >= -1e-9) & (u <= 1 + 1e-9) & (denom != 0)
    return np.where(ok, t, np.inf).min(axis=2, initial=np.inf)


def every_segment_nearest(points, segments):
    """Distance (B, S) from points to every segment and the nearest points (B, S, 2)."""
    start, s = segments[None, :, :2], segments[None, :, 2:] - segments[None, :, :2]
    u = np.clip(
        ((points[:, None] - start) * s).sum(axis=2) / np.maximum((s * s).sum(axis=2), 1e-24), 0, 1
    )
    nearest = start + u[..., None] * s
    delta = points[:, None, :] - nearest
    return np.hypot(delta[..., 0], delta[..., 1]), nearest


def many_segment_world(name):
    """A BARN field, the maze, or 300 random walls (a few long, axis aligned)."""
    if name == "barn:3":
        os.environ.setdefault("FAPF_DATA", str(Path(__file__).parent / "data"))
        from fapf_core.study.sources import load_scenarios

        return World.from_scenario(load_scenarios(name)[0])
    if name == "maze":
        return World.from_scenario(load_scenario(name))
    rng = np.random.default_rng(7)
    starts = rng.uniform(-9, 9, (300, 2))
    ends = starts + rng.normal(0, 1.5, (300, 2))
    ends[:10] = starts[:10] + [17, 0]
    return world_of(walls=[wall(*a, *b) for a, b in zip(starts, ends, strict=True)])


@pytest.mark.parametrize("name", ["barn:3", "maze", "random walls"])
def test_scan_of_many_segments_equals_testing_every_segment(name):
    world = many_segment_world(name)
    rng = np.random.default_rng(11)
    x0, y0, x1, y1 = world.bounds
    origins = rng.uniform([x0 - 2, y0 - 2], [x1 + 2, y1 + 2], (1500, 2))
    grid = np.stack(np.meshgrid(np.linspace(x0, x1, 31), np.linspace(y0, y1, 31)), -1)
    origins = np.vstack((origins, grid.reshape(-1, 2)))  # on cell and wall coordinates too
    angles = rng.uniform(-np.pi, np.pi, (len(origins), 9))
    angles[:, :5] = [0.0, np.pi / 2, -np.pi / 2, np.pi, np.pi / 4]
    cos, sin = np.cos(angles), np.sin(angles)
    ranges, clear = world.scan(origins, cos, sin, 0.0)
    assert np.array_equal(ranges, every_segment_hit(origins, cos, sin, world.segments))
    assert np.isfinite(ranges).mean() > 0.3  # the sample does hit walls
    dist = every_segment_nearest(origins, world.segments)[0].min(axis=1)
    assert np.array_equal(np.abs(clear), dist)


def test_nearest_obstacles_are_each_groups_nearest_segment():
    world = many_segment_world("barn:3")
    points = np.random.default_rng(2).uniform(world.bounds[:2], world.bounds[2:], (300, 2))
    dist, near = world.nearest_obstacles(points, 0.0)
    every, nearest = every_segment_nearest(points, world.segments)
    groups = world.segment_groups
    spread = np.where(groups >= 0, every[:, np.maximum(groups, 0)], np.inf)  # (B, G, L)
    pick = groups[np.arange(len(groups)), spread.argmin(axis=2)]
    rows = np.arange(len(points))[:, None]
    assert np.array_equal(dist, every[rows, pick]) and np.array_equal(near, nearest[rows, pick])


# --- moving obstacles and goals ---


def test_moving_obstacles_and_goal_are_where_np_interp_puts_them():
    for name in ("static_moving", "moving_target"):
        world = World.from_scenario(load_scenario(name))
        paths = [path for _, path in world.movers] + [world.goal_path] * (
            world.goal_path is not None
        )
        knots = np.concatenate([p.times[::37] for p in paths])
        for t in np.concatenate(
            ([-1.0, 0.0, 1e9], knots, np.random.default_rng(0).uniform(0, 160, 300))
        ):
            moving = world.circles_at(t)[len(world.circles) :]
            for (radius, path), circle in zip(world.movers, moving, strict=True):
                expected = [np.interp(t, path.times, path.points[:, i]) for i in (0, 1)]
                assert circle.tolist() == [*expected, radius]
            if world.goal_path is not None:
                goal = world.goal_path
                expected = [np.interp(t, goal.times, goal.points[:, i]) for i in (0, 1)]
                assert world.goal_at(t).tolist() == expected


def test_interp_equals_np_interp_with_repeated_times_and_outside_the_range():
    from fapf_core.motion import interp

    rng = np.random.default_rng(4)
    times = np.sort(np.round(rng.uniform(0, 10, 40), 1))  # with repeats
    values = rng.normal(size=40)
    for t in np.concatenate((times, rng.uniform(-1, 11, 500))):
        assert interp(t, times, values) == np.interp(t, times, values)
