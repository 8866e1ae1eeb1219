"""Ellipsotope geometry against independent computations: vertex enumeration, dense
sampling, a general-purpose optimizer (cvxpy), the Ellipsoid class."""

import itertools

import cvxpy as cp
import numpy as np
import pytest

import setnmpc as sn
from setnmpc import Ellipsotope
from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError


def _random_set(rng, n=3, k=3, ranks=(2, 1)):
    return Ellipsotope(rng.normal(size=n), rng.normal(size=(n, k)),
                       [rng.normal(size=(n, r)) for r in ranks])


def _support_cvxpy(ms, direction):
    """max nᵀx over M by a general conic solver (independent of the closed form)."""
    xi = cp.Variable(ms.generators.shape[1])
    vs = [cp.Variable(t.shape[1]) for t in ms.terms]
    x = ms.center + ms.generators @ xi + sum(t @ v for t, v in zip(ms.terms, vs, strict=True))
    cons = [cp.abs(xi) <= 1] + [cp.norm(v, 2) <= 1 for v in vs]
    return cp.Problem(cp.Maximize(direction @ x), cons).solve(solver=cp.CLARABEL)


def test_support_matches_a_conic_solver_and_enumeration():
    rng = np.random.default_rng(11)
    ms = _random_set(rng)
    dirs = rng.normal(size=(20, 3))
    exact = ms.support(dirs)
    for d, h in zip(dirs, exact, strict=True):
        assert h == pytest.approx(_support_cvxpy(ms, d), abs=1e-7)
    # the generator part by enumerating every vertex of the box
    zono = Ellipsotope(ms.center, ms.generators)
    verts = np.array(list(itertools.product([-1.0, 1.0], repeat=3))) @ ms.generators.T
    assert np.allclose(zono.support(dirs), (verts @ dirs.T).max(axis=0) + dirs @ ms.center,
                       atol=1e-12)


def test_support_point_attains_the_support_and_lies_in_the_set():
    rng = np.random.default_rng(2)
    ms = _random_set(rng)
    for d in rng.normal(size=(10, 3)):
        p = ms.support_point(d)
        assert d @ p == pytest.approx(ms.support(d), rel=1e-12, abs=1e-12)
        assert ms.contains(p, tol=1e-7)


def test_one_term_is_the_ellipsoid():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(3, 3))
    ell = sn.Ellipsoid(rng.normal(size=3), a @ a.T)
    ms = Ellipsotope.from_ellipsoid(ell)
    dirs = rng.normal(size=(50, 3))
    assert np.allclose(ms.support(dirs), ell.support(dirs), atol=1e-12)
    assert np.allclose(ms.bounding_ellipsoid().shape, ell.shape, atol=1e-12)


def test_affine_sum_and_projection_are_exact():
    rng = np.random.default_rng(4)
    m1, m2 = _random_set(rng), _random_set(rng, k=1, ranks=(3,))
    a, b = rng.normal(size=(2, 3)), rng.normal(size=2)
    dirs = rng.normal(size=(200, 2))
    # support of A M + b is h_M(Aᵀ n) + nᵀb; of a sum the sum of supports
    assert np.allclose(m1.affine(a, b).support(dirs), m1.support(dirs @ a) + dirs @ b,
                       atol=1e-12)
    d3 = rng.normal(size=(200, 3))
    assert np.allclose(m1.plus(m2).support(d3), m1.support(d3) + m2.support(d3), atol=1e-12)
    proj = m1.project([0, 2])
    embed = np.zeros((200, 3))
    embed[:, [0, 2]] = dirs
    assert np.allclose(proj.support(dirs), m1.support(embed), atol=1e-12)


def test_bounding_ellipsoid_contains_the_set_and_is_tight_along_its_direction():
    rng = np.random.default_rng(5)
    ms = _random_set(rng)
    dirs = rng.normal(size=(500, 3))
    for ell in (ms.bounding_ellipsoid(), ms.bounding_ellipsoid(direction=dirs[0])):
        assert np.all(ell.support(dirs) >= ms.support(dirs) - 1e-12)
    tight = ms.bounding_ellipsoid(direction=dirs[0])
    assert tight.support(dirs[0]) == pytest.approx(ms.support(dirs[0]), rel=1e-9)
    # strictly larger than the exact set somewhere: the outer sum is an approximation
    assert np.max(ms.bounding_ellipsoid().support(dirs) - ms.support(dirs)) > 1e-3


def test_fold_keeps_window_terms_and_encloses():
    rng = np.random.default_rng(6)
    ms = Ellipsotope(np.zeros(3), rng.normal(size=(3, 2)),
                     [rng.normal(size=(3, 1)) * s for s in (1.0, 0.1, 0.01, 2.0, 0.5)])
    folded = ms.fold(3, keep=1)
    assert len(folded.terms) == 1 + 3                      # the persistent one + window
    assert np.array_equal(folded.terms[0], ms.terms[0])     # persistent term untouched
    assert np.array_equal(folded.generators, ms.generators)  # generators never folded
    dirs = rng.normal(size=(500, 3))
    assert np.all(folded.support(dirs) >= ms.support(dirs) - 1e-12)
    assert ms.fold(10) is ms


def test_contains_members_and_rejects_points_outside():
    rng = np.random.default_rng(7)
    for n in (2, 3):
        ms = _random_set(rng, n=n)
        assert np.all(ms.contains(ms.sample(2000, rng), tol=1e-9))
        assert np.all(ms.contains(ms.vertices(2000, rng), tol=1e-7))
        dirs = rng.normal(size=(100, n))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        outside = np.array([ms.support_point(d) + 1e-3 * d for d in dirs])
        assert not np.any(ms.contains(outside, tol=1e-6))


def test_distance_to_brackets_the_distance():
    rng = np.random.default_rng(8)
    ms = _random_set(rng)
    dirs = rng.normal(size=(30, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    pts = np.array([ms.support_point(d) + 0.5 * d for d in dirs])
    upper, lower = ms.distance_to(pts)
    assert np.all(lower <= upper + 1e-12)
    assert np.all(lower <= 0.5 + 1e-9)      # 0.5 along the normal of a supporting plane
    assert np.all(upper >= 0.5 - 1e-9)      # ... which is at distance exactly 0.5
    assert np.allclose(upper, 0.5, atol=1e-3)


def test_boundary_points_lie_on_the_boundary():
    rng = np.random.default_rng(9)
    ms = _random_set(rng, n=2)
    pts = ms.boundary(400)
    assert np.all(ms.contains(pts, tol=1e-9))
    centre = ms.center
    pushed = centre + 1.001 * (pts - centre)
    assert not np.any(ms.contains(pushed, tol=1e-9))


def test_gaussian_set_accepts_structured_means():
    rng = np.random.default_rng(10)
    ms = _random_set(rng)
    s = sn.GaussianSet(ms, 0.01 * np.eye(3))
    assert s.is_structured and s.dim == 3
    conf = s.confidence_set(3.0)
    dirs = rng.normal(size=(50, 3))
    expect = ms.support(dirs) + 3.0 * np.sqrt(np.einsum("ki,ki->k", dirs @ (0.01 * np.eye(3)),
                                                        dirs))
    assert np.allclose(conf.support(dirs), expect, atol=1e-12)


@pytest.mark.parametrize("args, argument", [
    ((np.zeros(2), np.ones((3, 1))), "generators"),
    ((np.zeros(2), None, [np.ones((2, 1)) * np.nan]), "terms[0]"),
    ((np.zeros(2), None, "abc"), "terms"),
])
def test_bad_sets_are_refused(args, argument):
    with pytest.raises((DimensionError, InvalidInputError, InvalidTypeError)) as info:
        Ellipsotope(*args)
    assert info.value.argument == argument


def test_bad_fold_window_is_refused():
    ms = Ellipsotope(np.zeros(2), None, [np.eye(2)])
    with pytest.raises(InvalidInputError) as info:
        ms.fold(0)
    assert info.value.argument == "window"
