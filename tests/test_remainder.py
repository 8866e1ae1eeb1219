"""Linearization-error bounds against dense Monte Carlo sampling of the true error."""

import casadi as ca
import numpy as np
import pytest

from setnmpc import Ellipsoid
from setnmpc.linearization import affine_errors, axis_points_batch, fit_affine
from setnmpc.remainder import box_shape, linearization_bounds


def _functions(expr_builder, nz):
    z = ca.SX.sym("z", nz)
    expr = expr_builder(z)
    f = ca.Function("f", [z], [expr])
    jac = ca.Function("j", [z], [ca.jacobian(expr, z)])
    return (lambda pts: np.array(f.map(len(pts))(pts.T)).T,
            lambda pts: np.array([np.array(jac(p)) for p in pts]))


def _bounds_and_samples(f, jac, center, shape, rng, n_samples=20_000):
    samples = axis_points_batch(center[None], shape[None], 1)
    pts = samples.points[0]
    values = f(pts)[None]
    jacobians = jac(pts)[None]
    b, J, _ = fit_affine(samples, values, jacobians, 1.0)
    bounds = linearization_bounds(samples, values, jacobians, b, J, f)[0]
    inside = Ellipsoid(center, shape).sample(n_samples, rng)
    # the boundary too: the largest errors of a convex error lie there
    directions = rng.normal(size=(n_samples, center.size))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    root = Ellipsoid(center, shape).sqrt
    surface = center + directions @ root.T
    points = np.concatenate([center[None], inside, surface])
    errors = np.abs(affine_errors(b, J, points[None], f(points)[None]))[0]
    return bounds, errors.max(axis=0)


def _random_shape(rng, n, scales):
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return q @ np.diag(np.asarray(scales) ** 2) @ q.T


def test_quadratic_model_bound_holds_and_is_attained():
    rng = np.random.default_rng(0)
    f, jac = _functions(lambda z: ca.vertcat(z[0] ** 2 + 3 * z[0] * z[1], z[1] ** 2 - z[0] * z[2],
                                             2 * z[2]), 3)
    for _ in range(5):
        center = rng.normal(size=3)
        shape = _random_shape(rng, 3, rng.uniform(0.1, 2.0, 3))
        bounds, sampled = _bounds_and_samples(f, jac, center, shape, rng)
        assert np.all(sampled <= bounds * (1 + 1e-9) + 1e-12)
        # second order is exact for a quadratic: Monte Carlo gets close to the bound
        np.testing.assert_allclose(sampled[:2], bounds[:2], rtol=0.05)
        assert bounds[2] < 1e-12   # the linear component gets no inflation


@pytest.mark.parametrize("heading_deg", [1.0, 5.0, 15.0, 25.0])
def test_walking_robot_dynamics_bound_holds(heading_deg):
    """The robot's step over (x, y, φ, d); a tilted set as the filter produces them."""
    rng = np.random.default_rng(int(heading_deg))
    T = 0.01

    def step(z):
        heading = z[2] + 0.03 + z[3]
        return ca.vertcat(z[0] + T * ca.cos(heading), z[1] + T * ca.sin(heading), heading)

    f, jac = _functions(step, 4)
    for _ in range(4):
        half = np.deg2rad(heading_deg)
        root = np.diag([0.02, 0.01, half, np.deg2rad(0.2)])
        root[1, 2] = 0.5 * 0.01      # position-heading correlation
        rot, _ = np.linalg.qr(np.eye(4) + 0.3 * rng.normal(size=(4, 4)))
        shape = root @ rot @ rot.T @ root.T
        center = np.array([1.0, 0.1, rng.uniform(-0.3, 0.3), 0.0])
        bounds, sampled = _bounds_and_samples(f, jac, center, shape, rng)
        assert np.all(sampled <= bounds * (1 + 1e-6) + 1e-15), (sampled, bounds)
        assert bounds[2] < 1e-12     # the heading is linear: no inflation there


def test_range_measurement_bound_holds():
    rng = np.random.default_rng(3)
    marks = np.array([[0.0, 1.0], [1.5, 1.0], [3.0, 1.0]])
    f, jac = _functions(lambda z: ca.vertcat(*[ca.sqrt((z[0] - a) ** 2 + (z[1] - b) ** 2)
                                               for a, b in marks]), 3)
    for width in (0.01, 0.1, 0.5):
        shape = _random_shape(rng, 3, [width, 0.5 * width, 0.2])
        center = np.array([rng.uniform(2.0, 8.0), 0.1, 0.0])
        bounds, sampled = _bounds_and_samples(f, jac, center, shape, rng)
        assert np.all(sampled <= bounds * (1 + 1e-6) + 1e-15), (width, sampled, bounds)


def test_box_shape_holds_the_box_corners():
    rng = np.random.default_rng(4)
    for k in (1, 2, 3, 5):
        r = rng.uniform(0.0, 2.0, size=(1, k))
        r[0, 0] = 0.0 if k > 1 else r[0, 0]
        shape = box_shape(r)[0]
        corners = np.array(np.meshgrid(*[[-1, 1]] * k)).reshape(k, -1).T * r[0]
        assert np.all(Ellipsoid(np.zeros(k), shape).contains(corners, tol=1e-9))
        # trace-minimal: (Σ r)² is the smallest trace of a diagonal enclosure
        assert np.trace(shape) == pytest.approx(r.sum() ** 2)
