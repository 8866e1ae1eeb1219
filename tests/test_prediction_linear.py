"""Linear prediction of sets of densities, checked by Monte Carlo simulation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import setnmpc as sn
from tests.strategies import random_psd


@settings(derandomize=True, deadline=None, max_examples=20)
@given(st.integers(2, 4), st.integers(1, 3), st.integers(0, 2**32 - 1))
def test_sampled_predictions_fall_in_the_predicted_set(n, r, seed):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    B_u, B_w, B_d = (rng.standard_normal((n, k)) for k in (1, n, r))
    u = rng.standard_normal(1)
    state = sn.GaussianSet(sn.Ellipsoid(rng.standard_normal(n), random_psd(rng, n)),
                           random_psd(rng, n))
    noise_cov = random_psd(rng, n, scale=0.3)
    bias = sn.Ellipsoid(rng.standard_normal(r), random_psd(rng, r, rank=rng.integers(1, r + 1)))
    pred = sn.predict_linear(state, A, B_u, u, B_w, noise_cov, B_d, bias)

    # Means: every (member mean, bias) pair through the true map lands in the mean set.
    m = state.mean_set.sample(20_000, rng)
    d = bias.sample(20_000, rng)
    means = m @ A.T + B_u @ u + d @ B_d.T
    assert np.all(pred.mean_set.contains(means, tol=1e-8))

    # Covariance: simulate one member with noise; sample covariance matches.
    x = state.sample(200_000, rng, mean=state.center)
    w = rng.multivariate_normal(np.zeros(n), noise_cov, size=200_000)
    x_next = x @ A.T + B_u @ u + B_d @ bias.center + w @ B_w.T
    expected = A @ state.cov @ A.T + B_w @ noise_cov @ B_w.T
    assert np.allclose(pred.cov, expected)
    scale = np.sqrt(np.outer(np.diag(expected), np.diag(expected)))
    assert np.all(np.abs(np.cov(x_next.T) - expected) <= 0.02 * scale + 1e-12)
    tol = 0.02 * np.sqrt(np.diag(expected)).max()
    assert np.allclose(x_next.mean(axis=0), pred.center, atol=tol)


def test_prediction_without_bias_is_exact_affine_image():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((3, 3))
    state = sn.GaussianSet(sn.Ellipsoid(np.ones(3), random_psd(rng, 3)), np.eye(3))
    pred = sn.predict_linear(state, A, np.zeros((3, 1)), [0.0], np.eye(3), np.zeros((3, 3)),
                             np.zeros((3, 1)), sn.Ellipsoid.point([0.0]))
    assert np.allclose(pred.mean_set.shape, A @ state.mean_set.shape @ A.T)
    assert np.allclose(pred.center, A @ np.ones(3))


def test_bad_arguments_name_the_problem():
    state = sn.GaussianSet(sn.Ellipsoid(np.zeros(2), np.eye(2)), np.eye(2))
    bias = sn.Ellipsoid.point([0.0])
    good = dict(A=np.eye(2), B_u=np.ones((2, 1)), u=[0.0], B_w=np.eye(2),
                noise_cov=np.eye(2), B_d=np.ones((2, 1)), bias_set=bias)
    with pytest.raises(TypeError, match="state_set"):
        sn.predict_linear("x", **good)
    with pytest.raises(ValueError, match="A must have 2 rows"):
        sn.predict_linear(state, **{**good, "A": np.eye(3)})
    with pytest.raises(ValueError, match="B_d must have 1 columns"):
        sn.predict_linear(state, **{**good, "B_d": np.ones((2, 2))})
    with pytest.raises(ValueError, match="noise_cov must be positive"):
        sn.predict_linear(state, **{**good, "noise_cov": -np.eye(2)})
    with pytest.raises(TypeError, match="bias_set"):
        sn.predict_linear(state, **{**good, "bias_set": np.zeros(1)})
