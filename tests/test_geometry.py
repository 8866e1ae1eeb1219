"""Walls: construction, validation, projection and support against brute force."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formulations import HalfPlane, Line, Polygon, Segment, Walls

SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]


def _brute_project(wall, point, samples):
    """Nearest of many points sampled densely in the wall (independent of project())."""
    d = np.linalg.norm(samples - point, axis=1)
    return samples[np.argmin(d)], d.min()


def _square_samples(n=401):
    g = np.linspace(0, 1, n)
    xx, yy = np.meshgrid(g, g)
    return np.column_stack([xx.ravel(), yy.ravel()])


def test_halfplane_normalises_and_projects():
    w = HalfPlane([0, 2], 4)  # y <= 2
    assert np.allclose(w.normal, [0, 1]) and w.offset == pytest.approx(2)
    assert np.allclose(w.project([3, 5]), [3, 2])
    assert np.allclose(w.project([3, -1]), [3, -1])
    assert w.min_dot([0, -1]) == pytest.approx(-2)
    assert w.min_dot([1, 0]) == -np.inf


def test_line_projects_and_min_dot():
    w = Line([1, 1], 1)
    p = w.project([[2, 2], [0, 0]])
    assert np.allclose(p @ np.array([1, 1]), 1)
    assert w.min_dot([2, 2]) == pytest.approx(np.sqrt(2) * 2 / np.sqrt(2))
    assert w.min_dot([1, 0]) == -np.inf


def test_segment_projection_and_point_segment():
    s = Segment([0, 0], [2, 0])
    assert np.allclose(s.project([[1, 3], [-1, 1], [5, -2]]), [[1, 0], [0, 0], [2, 0]])
    pt = Segment([1, 1], [1, 1])
    assert pt.length == 0 and np.allclose(pt.project([5, 5]), [1, 1])
    assert pt.vertices.shape == (1, 2)
    a_eq, b_eq = pt.equalities
    assert np.allclose(a_eq @ [1, 1], b_eq)
    s3 = Segment([0, 0, 0], [1, 1, 1])
    a_eq, b_eq = s3.equalities
    assert a_eq.shape == (2, 3) and np.allclose(a_eq @ [0.5, 0.5, 0.5], b_eq)


def test_polygon_orientation_and_inequalities():
    cw = Polygon(SQUARE[::-1])
    a, b = cw.inequalities
    assert np.all(a @ np.array([0.5, 0.5]) < b)
    assert np.allclose(np.linalg.norm(a, axis=1), 1)


def test_polygon_projection_matches_brute_force():
    poly = Polygon(SQUARE)
    samples = _square_samples()
    rng = np.random.default_rng(3)
    for p in rng.uniform(-2, 3, size=(30, 2)):
        _, dref = _brute_project(poly, p, samples)
        assert np.linalg.norm(poly.project(p) - p) == pytest.approx(dref, abs=3e-3)


def test_from_inequalities_2d_and_3d():
    box = Polygon.from_inequalities([[-1, 0], [1, 0], [0, 1], [0, -1]], [-3, 4, 1, 1])
    assert box.dim == 2 and len(box.vertices) == 4
    assert np.allclose(sorted(map(tuple, box.vertices)), [(3, -1), (3, 1), (4, -1), (4, 1)])
    cube = Polygon.from_inequalities(np.vstack([np.eye(3), -np.eye(3)]), np.ones(6))
    assert cube.dim == 3 and len(cube.vertices) == 8
    assert np.allclose(cube.project([3, 0.5, -5]), [1, 0.5, -1])
    assert np.allclose(cube.project([0.2, 0.1, 0.3]), [0.2, 0.1, 0.3])
    assert cube.min_dot([1, 1, 1]) == pytest.approx(-3)


def test_walls_union_takes_nearest_member():
    w = Walls([Segment([0, 0], [1, 0]), Walls([HalfPlane([1, 0], -5)])])
    assert len(w.members) == 2
    assert np.allclose(w.project([-4, 0]), [-5, 0])
    assert np.allclose(w.project([0.5, 1]), [0.5, 0])
    assert w.min_dot([0, 1]) == pytest.approx(0.0) or w.min_dot([0, 1]) == -np.inf


@pytest.mark.parametrize(("factory", "match"), [
    (lambda: HalfPlane([0, 0], 1), "normal"),
    (lambda: Line([np.nan, 1], 0), "normal"),
    (lambda: HalfPlane([1, 0], np.inf), "offset"),
    (lambda: Segment([0, 0], [1, 0, 0]), "end"),
    (lambda: Polygon([[0, 0], [1, 0], [0.2, 0.2], [0, 1]]), "convex"),
    (lambda: Polygon([[0, 0], [1, 1], [2, 2]]), "collinear"),
    (lambda: Polygon([[0, 0], [1, 0]]), "at least 3"),
    (lambda: Polygon([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), "vertices"),
    (lambda: Polygon([[0, 0], [1, 0], [1, 0], [0, 1]]), "distinct"),
    # A pentagram: every turn has the same sign but it winds twice.
    (lambda: Polygon([[np.cos(t), np.sin(t)] for t in np.arange(5) * 4 * np.pi / 5]), "convex"),
    (lambda: Polygon.from_inequalities([[1, 0], [-1, 0]], [1, 1]), "unbounded"),
    (lambda: Polygon.from_inequalities([[1, 0], [-1, 0], [0, 1], [0, -1]], [-1, -1, 1, 1]),
     "empty"),
    (lambda: Polygon.from_inequalities([[1, 0], [-1, 0], [0, 1], [0, -1]], [0, 0, 1, 1]),
     "interior"),
    (lambda: Polygon.from_inequalities([[0, 0], [1, 0]], [1, 1]), "zero rows"),
    (lambda: Polygon.from_inequalities([[1, 0], [0, 1]], [1, 1, 1]), "b"),
    (lambda: Walls([]), "at least one"),
    (lambda: Walls([HalfPlane([1, 0], 0), HalfPlane([1, 0, 0], 0)]), "dimension"),
])
def test_bad_input_raises_value_error(factory, match):
    with pytest.raises(ValueError, match=match):
        factory()


def test_bad_types_raise_type_error():
    with pytest.raises(TypeError, match="offset"):
        HalfPlane([1, 0], "a")
    with pytest.raises(TypeError, match="Wall"):
        Walls([HalfPlane([1, 0], 0), 3])
    with pytest.raises(ValueError, match="points"):
        Segment([0, 0], [1, 0]).project([1, 2, 3])


@settings(derandomize=True, deadline=None, max_examples=60)
@given(st.lists(st.floats(-5, 5), min_size=2, max_size=2),
       st.floats(0.1, 3), st.integers(3, 9))
def test_regular_polygon_projection_is_feasible_and_optimal(point, radius, m):
    theta = 2 * np.pi * np.arange(m) / m
    poly = Polygon(radius * np.column_stack([np.cos(theta), np.sin(theta)]))
    p = np.array(point)
    q = poly.project(p)
    assert poly.contains(q, tol=1e-9)
    # Optimality: (p − q)ᵀ(v − q) ≤ 0 for every vertex v (variational inequality).
    assert np.all((poly.vertices - q) @ (p - q) <= 1e-9)


def test_normals_at_extreme_scales_are_normalised_exactly():
    """A normal of 1e±200 is valid: its norm must not over- or underflow."""
    from setnmpc import Ellipsoid
    from solvers import exact_distance

    ellipsoid = Ellipsoid([5.0, 5.0], np.eye(2))
    expected = 10.0 / np.sqrt(2.0) - 1.0
    for scale in (1e200, 1e-200, 1.0):
        wall = HalfPlane([scale, scale], 0.0)
        np.testing.assert_allclose(wall.normal, [2 ** -0.5, 2 ** -0.5], rtol=1e-15)
        assert exact_distance(ellipsoid, wall) == pytest.approx(expected, rel=1e-12)
    assert HalfPlane([1e200, 0.0], 3e200).offset == pytest.approx(3.0)
    assert Line([0.0, 1e-300], 2e-300).offset == pytest.approx(2.0)
