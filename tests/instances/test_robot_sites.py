"""The warehouse and indoor cost models against independent computations."""

import numpy as np
import pytest

from gtspbench.instances.families import site
from gtspbench.instances.generators import warehouse
from gtspbench.instances.generators.visibility import blocked, shortest_paths


def _aisle_formula(p: np.ndarray, q: np.ndarray, depot_is_p: bool) -> float:
    """Walking distance by the aisle geometry: along one aisle |dy|; else up or down to the
    best cross aisle, across, and along the other aisle."""
    if not depot_is_p and np.isclose(p[0], q[0]):
        return abs(p[1] - q[1])
    return min(abs(p[1] - y) + abs(p[0] - q[0]) + abs(q[1] - y) for y in warehouse.cross_aisle_y())


@pytest.mark.parametrize("index", [0, 1, 2])
def test_warehouse_costs_are_the_aisle_geometry(index):
    s = site("warehouse", index)
    walk = s.coords.copy()  # back from the drawn rack face to the aisle centre line
    walk[1:, 0] = warehouse.aisle_x()[np.argmin(np.abs(walk[1:, 0, None] - warehouse.aisle_x()), axis=1)]
    rng = np.random.default_rng(index)
    for i, j in rng.integers(0, len(walk), (300, 2)):
        a, b = (i, j) if i == 0 or j != 0 else (j, i)
        expected = 0.0 if a == b else _aisle_formula(walk[a], walk[b], depot_is_p=a == 0)
        assert s.costs[i, j] == pytest.approx(expected)


def test_visibility_without_obstacles_is_euclidean():
    pts = np.random.default_rng(0).random((12, 2)) * 10
    d = shortest_paths(pts, np.array([[100.0, 100.0, 101.0, 101.0]]))
    np.testing.assert_allclose(d, np.linalg.norm(pts[:, None] - pts[None], axis=2))


def test_visibility_goes_around_a_wall_and_through_a_door():
    wall = np.array([[4.9, -5.0, 5.1, 5.0]])
    d = shortest_paths(np.array([[0.0, 0.0], [10.0, 0.0]]), wall)
    corner = np.hypot(4.9, 5.0)  # to a corner, along its short side, down again
    assert d[0, 1] == pytest.approx(2 * corner + 0.2)
    door = np.array([[4.9, -5.0, 5.1, -0.5], [4.9, 0.5, 5.1, 5.0]])  # a 1 m gap at y in (-0.5, 0.5)
    assert shortest_paths(np.array([[0.0, 0.0], [10.0, 0.0]]), door)[0, 1] == pytest.approx(10.0)


def test_segments_along_a_wall_face_or_through_a_corner_are_free():
    box = np.array([[0.0, 0.0, 1.0, 1.0]])
    a = np.array([[-1.0, 0.0], [-1.0, -1.0], [-1.0, 0.5]])
    b = np.array([[2.0, 0.0], [2.0, 2.0], [2.0, 0.5]])
    assert blocked(a, b, box).tolist() == [False, True, True]
    assert not blocked(np.array([[-1.0, 1.0]]), np.array([[1.0, -1.0]]), box)[0]  # touches the corner (0, 0)


def _inside(points: np.ndarray, boxes) -> np.ndarray:
    b = np.asarray(boxes)
    return np.any(
        (points[:, None, 0] > b[None, :, 0])
        & (points[:, None, 0] < b[None, :, 2])
        & (points[:, None, 1] > b[None, :, 1])
        & (points[:, None, 1] < b[None, :, 3]),
        axis=1,
    )


@pytest.mark.parametrize("family, obstacles", [("warehouse", "racks"), ("indoor", "walls")])
def test_sites_expose_their_obstacles_and_no_point_lies_inside_one(family, obstacles):
    s = site(family, 4)
    boxes = getattr(s, obstacles)
    assert len(boxes) >= 10
    assert not _inside(s.coords, boxes).any()


def test_dubins_site_has_eight_headings_per_target():
    s = site("dubins", 0)
    for c in range(1, s.cluster_of.max() + 1):
        members = s.cluster_of == c
        assert len(np.unique(s.coords[members], axis=0)) == 1
        assert np.allclose(np.sort(s.headings[members]), np.arange(8) * np.pi / 4)


def test_family_figure_draws_a_site(tmp_path):
    from gtspbench.publish.site_figures import robot_family_figure

    path = robot_family_figure("indoor", tmp_path, indices=(0,))
    assert path.name == "family-indoor.png" and path.stat().st_size > 10_000
