"""Outer Minkowski sums: Monte Carlo enclosure, grid optimality, known answers."""

import numpy as np
import pytest
from hypothesis import given, settings

import setnmpc as sn
from setnmpc.minkowski import sum_shape
from tests.strategies import psd_pairs

SETTINGS = settings(derandomize=True, deadline=None, max_examples=30)


@SETTINGS
@given(psd_pairs())
def test_outer_sum_contains_every_sampled_sum(pair):
    rng, n, X1, X2 = pair
    e1 = sn.Ellipsoid(rng.standard_normal(n), X1)
    e2 = sn.Ellipsoid(rng.standard_normal(n), X2)
    # Sample on the boundaries too: interior points alone would hide a loose test.
    s1 = np.vstack([e1.sample(10_000, rng), e1.affine(1.0).sample(1, rng)])
    s2 = e2.sample(10_001, rng)
    sums = s1 + s2
    for method in ("trace", "volume"):
        outer = sn.minkowski_sum(e1, e2, method=method)
        assert np.all(outer.contains(sums, tol=1e-8)), method
    direction = rng.standard_normal(n)
    outer = sn.minkowski_sum(e1, e2, method="direction", direction=direction)
    assert np.all(outer.contains(sums, tol=1e-8))


@SETTINGS
@given(psd_pairs())
def test_outer_sum_contains_sums_of_extreme_points(pair):
    # The support points of the summands along a shared direction add to a boundary
    # point of the exact sum: the hardest points for an outer bound.
    rng, n, X1, X2 = pair
    e1 = sn.Ellipsoid(np.zeros(n), X1)
    e2 = sn.Ellipsoid(np.zeros(n), X2)
    dirs = rng.standard_normal((2000, n))
    pts = np.array([e1.support_point(a) + e2.support_point(a) for a in dirs])
    outer = sn.minkowski_sum(e1, e2)
    assert np.all(outer.contains(pts, tol=1e-8))


@SETTINGS
@given(psd_pairs())
def test_trace_optimal_p_beats_a_fine_grid(pair):
    _, _, X1, X2 = pair
    e1, e2 = sn.Ellipsoid(np.zeros(len(X1)), X1), sn.Ellipsoid(np.zeros(len(X1)), X2)
    best = sn.minkowski_sum(e1, e2, method="trace").trace
    grid = np.logspace(-4, 4, 4001)
    traces = [np.trace(sum_shape(X1, X2, p)) for p in grid]
    assert best <= min(traces) * (1 + 1e-12)
    assert best == pytest.approx((np.sqrt(np.trace(X1)) + np.sqrt(np.trace(X2))) ** 2,
                                 rel=1e-12)


@SETTINGS
@given(psd_pairs())
def test_volume_optimal_p_beats_a_fine_grid(pair):
    _, n, X1, X2 = pair
    e1, e2 = sn.Ellipsoid(np.zeros(n), X1), sn.Ellipsoid(np.zeros(n), X2)
    rank = np.linalg.matrix_rank(X1 + X2, tol=1e-9)

    def pseudo_logdet(shape):
        # Volume on the joint range (the sum is flat when both summands are).
        return float(np.sum(np.log(np.linalg.eigvalsh(shape)[-rank:])))

    best = pseudo_logdet(sn.minkowski_sum(e1, e2, method="volume").shape)
    grid = np.logspace(-4, 4, 2001)
    assert best <= min(pseudo_logdet(sum_shape(X1, X2, p)) for p in grid) + 1e-9


@SETTINGS
@given(psd_pairs())
def test_direction_tight_sum_touches_the_true_support(pair):
    rng, n, X1, X2 = pair
    e1 = sn.Ellipsoid(rng.standard_normal(n), X1)
    e2 = sn.Ellipsoid(rng.standard_normal(n), X2)
    ell = rng.standard_normal(n)
    outer = sn.minkowski_sum(e1, e2, method="direction", direction=ell)
    # Support of an exact Minkowski sum is the sum of supports (attained by the sum
    # of the summands' support points, computed independently below).
    true_point = e1.support_point(ell) + e2.support_point(ell)
    assert outer.support(ell) == pytest.approx(true_point @ ell, rel=1e-10, abs=1e-12)


def test_known_answer_direction_tight():
    out = sn.minkowski_sum(sn.Ellipsoid([0, 0], np.eye(2)),
                           sn.Ellipsoid([0, 0], np.diag([1.0, 0.0])),
                           method="direction", direction=[1.0, 0.0])
    assert np.allclose(out.shape, np.diag([4.0, 2.0]))


def test_known_answer_trace_optimal():
    X2 = np.array([[1.0, 1.5], [1.5, 4.0]])
    out = sn.minkowski_sum(sn.Ellipsoid([1, 2], np.diag([4.0, 1.0])), sn.Ellipsoid([3, 4], X2))
    assert np.allclose(out.shape, [[10.0, 3.0], [3.0, 10.0]])
    assert np.allclose(out.center, [4.0, 6.0])
    from setnmpc.minkowski import trace_optimal_p

    assert trace_optimal_p(np.diag([4.0, 1.0]), X2) == pytest.approx(1.0)


def test_zero_summand_is_exact():
    e1 = sn.Ellipsoid([1.0, 2.0], [[2.0, 0.3], [0.3, 1.0]])
    for method in ("trace", "volume", "direction"):
        out = sn.minkowski_sum(e1, sn.Ellipsoid.point([1.0, 1.0]), method=method,
                               direction=[1.0, 0.0])
        assert np.allclose(out.shape, e1.shape)
        assert np.allclose(out.center, [2.0, 3.0])


def test_explicit_p_and_bad_arguments():
    e1 = sn.Ellipsoid([0, 0], np.eye(2))
    e2 = sn.Ellipsoid([0, 0], np.diag([1.0, 0.0]))
    assert np.allclose(sn.minkowski_sum(e1, e2, p=2.0).shape, 1.5 * np.eye(2) + 3 * e2.shape)
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="p must be"):
            sn.minkowski_sum(e1, e2, p=bad)
    with pytest.raises(ValueError, match="same dimension"):
        sn.minkowski_sum(e1, sn.Ellipsoid(np.zeros(3), np.eye(3)))
    with pytest.raises(ValueError, match="method"):
        sn.minkowski_sum(e1, e2, method="sum")
    with pytest.raises(ValueError, match="needs a direction"):
        sn.minkowski_sum(e1, e2, method="direction")
    with pytest.raises(ValueError, match="orthogonal"):
        sn.minkowski_sum(e1, e2, method="direction", direction=[0.0, 1.0])
    with pytest.raises(TypeError, match="e2 must be an Ellipsoid"):
        sn.minkowski_sum(e1, np.eye(2))
