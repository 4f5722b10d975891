"""Ray casting and clearance against every obstacle kind, on hand-computable layouts."""

import numpy as np
import pytest

from fapf_core import geometry
from fapf_core.scenario import parse_scenario
from fapf_core.world import World


def test_ray_hits_circle_segment_and_misses():
    origin = np.array([[0.0, 0.0]])
    angles = np.array([[0.0, np.pi / 2, np.pi, -np.pi / 2]])
    circles = np.array([[5.0, 0.0, 1.0]])
    segments = np.array([[-1.0, 3.0, 1.0, 3.0]])
    ranges = geometry.raycast(origin, angles, circles, segments)
    assert ranges[0, 0] == pytest.approx(4.0)
    assert ranges[0, 1] == pytest.approx(3.0)
    assert np.isinf(ranges[0, 2]) and np.isinf(ranges[0, 3])


def test_ray_through_a_shared_polygon_corner_still_hits():
    square = np.array([[1.0, -1.0, 1.0, 1.0], [1.0, 1.0, 3.0, 1.0]])
    ranges = geometry.raycast(
        np.array([[0.0, 0.0]]), np.array([[np.pi / 4]]), np.zeros((0, 3)), square
    )
    assert ranges[0, 0] == pytest.approx(np.sqrt(2))


def test_ray_starting_inside_a_circle_reads_zero():
    ranges = geometry.raycast(
        np.array([[5.0, 0.0]]), np.array([[0.3]]), np.array([[5.0, 0.0, 1.0]]), np.zeros((0, 4))
    )
    assert ranges[0, 0] == 0.0


def test_batched_raycast_equals_one_at_a_time():
    rng = np.random.default_rng(1)
    origins = rng.uniform(-5, 5, (16, 2))
    angles = rng.uniform(-np.pi, np.pi, (16, 5))
    circles = np.column_stack((rng.uniform(-5, 5, (10, 2)), rng.uniform(0.2, 1, 10)))
    segments = rng.uniform(-5, 5, (6, 4))
    batch = geometry.raycast(origins, angles, circles, segments)
    for b in range(16):
        one = geometry.raycast(origins[b : b + 1], angles[b : b + 1], circles, segments)
        assert np.array_equal(batch[b], one[0])


def test_world_clearance_and_nearest_point_per_obstacle():
    sc = parse_scenario(
        {
            "name": "g",
            "bounds": [-10, -10, 10, 10],
            "start": {"pose": [0, 0, 0]},
            "goal": {"position": [5, 5]},
            "circles": [{"center": [3, 0], "radius": 1}],
            "polygons": [{"vertices": [[-1, 2], [1, 2], [1, 4], [-1, 4]]}],
        },
        "inline",
    )
    world = World.from_scenario(sc)
    points = np.array([[0.0, 0.0], [0.0, 3.0]])
    clear = world.clearance(points, 0.0)
    assert clear[0] == pytest.approx(2.0)  # circle surface at x=2, box at y=2
    assert clear[1] < 0  # inside the box
    dist, nearest = world.nearest_obstacles(points[:1], 0.0)
    assert dist.shape == (1, 2)
    assert np.allclose(nearest[0, 0], [2.0, 0.0]) and np.allclose(nearest[0, 1], [0.0, 2.0])


def test_inside_polygons_agrees_with_matplotlib_on_concave_and_overlapping_shapes():
    from matplotlib.path import Path

    polygons = [
        np.array([[0, 0], [4, 0], [4, 4], [3, 4], [3, 1], [1, 1], [1, 4], [0, 4]], float),  # a U
        np.array([[2, 2], [6, 2], [6, 5], [2, 5]], float),  # overlaps the U's right arm
        np.array([[-3, -3], [-1, -3], [-2, -1]], float),
    ]
    points = np.random.default_rng(3).uniform(-4, 7, (4000, 2))
    expected = np.zeros(len(points), bool)
    for poly in polygons:
        expected |= Path(poly).contains_points(points)
    inside = geometry.PolygonSet.of(polygons).contains(points)
    assert inside.sum() > 500  # the sample does reach inside
    assert np.array_equal(inside, expected)
    assert not geometry.PolygonSet.of([]).contains(points).any()
