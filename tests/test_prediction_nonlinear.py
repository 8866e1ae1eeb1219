"""Nonlinear prediction: against predict_linear for affine models, exact Jacobians for
zero-width directions, Monte Carlo through the true dynamics, batches, bad input."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import setnmpc as sn
from formulations.scenarios import paper_scenario

SC = paper_scenario()


def predict_info(state, model, u, noise_cov, bias_set, **options):
    """``sn.predict`` and its diagnostics: ``predict_batch`` on a batch of one."""
    out = sn.predict_batch(state.center[None], state.mean_set.shape[None], state.cov[None],
                           np.atleast_1d(np.asarray(u, dtype=float)), model, noise_cov,
                           bias_set, **options)
    single = sn.predict(state, model, u, noise_cov, bias_set, **options)
    np.testing.assert_array_equal(single.center, out.centers[0])
    return out.state_set(0), out


def affine_model(A, B_u, B_w, B_d, b0) -> sn.Model:
    n = A.shape[0]
    x, u = ca.SX.sym("x", n), ca.SX.sym("u", B_u.shape[1])
    w, d = ca.SX.sym("w", B_w.shape[1]), ca.SX.sym("d", B_d.shape[1])
    dyn = ca.mtimes(ca.DM(A), x) + ca.mtimes(ca.DM(B_u), u) + ca.mtimes(ca.DM(B_w), w)
    return sn.Model(x, u, w, d, dyn + ca.mtimes(ca.DM(B_d), d) + ca.DM(b0))


def psd(rng: np.random.Generator, n: int, rank: int, scale: float) -> np.ndarray:
    root = rng.normal(size=(n, rank)) * scale
    return root @ root.T


@settings(derandomize=True, deadline=None, max_examples=25)
@given(st.integers(1, 4), st.integers(1, 3), st.integers(0, 2**31 - 1), st.integers(1, 3),
       st.sampled_from([0.0, 1.0, 10.0]), st.booleans())
def test_affine_model_reproduces_predict_linear(n, nd, seed, m, weight, singular):
    rng = np.random.default_rng(seed)
    A, B_u = rng.normal(size=(n, n)), rng.normal(size=(n, 2))
    B_w, B_d, b0 = rng.normal(size=(n, 2)), rng.normal(size=(n, nd)), rng.normal(size=n)
    model = affine_model(A, B_u, B_w, B_d, b0)
    rank = max(n - 1, 0) if singular else n
    state = sn.GaussianSet(sn.Ellipsoid(rng.normal(size=n), psd(rng, n, rank, 0.3)),
                           psd(rng, n, n, 0.2))
    bias = sn.Ellipsoid(rng.normal(size=nd), psd(rng, nd, nd, 0.1))
    u, noise = rng.normal(size=2), psd(rng, 2, 2, 0.1)
    got, info = predict_info(state, model, u, noise, bias, points_per_axis=m,
                           jacobian_weight=weight)
    # predict_linear has no intercept: shift the input so that B_u u' = B_u u + b0
    ref = sn.predict_linear(state, A, np.column_stack([B_u, b0]), np.append(u, 1.0), B_w,
                            noise, B_d, bias)
    scale = 1.0 + np.abs(ref.mean_set.shape).max()
    np.testing.assert_allclose(got.center, ref.center, atol=1e-12 * (1 + np.abs(ref.center)).max())
    np.testing.assert_allclose(got.mean_set.shape, ref.mean_set.shape, atol=1e-11 * scale)
    np.testing.assert_allclose(got.cov, ref.cov, atol=1e-11 * (1 + np.abs(ref.cov).max()))
    np.testing.assert_allclose(info.A[0], A, atol=1e-10)
    np.testing.assert_allclose(info.B_d[0], B_d, atol=1e-10)
    assert info.residuals[0] < 1e-10


def test_jacobian_weighted_and_value_only_fits_agree_for_affine_full_rank():
    rng = np.random.default_rng(4)
    A, B_u, B_w, B_d = (rng.normal(size=(3, 3)), rng.normal(size=(3, 1)),
                        rng.normal(size=(3, 3)), rng.normal(size=(3, 1)))
    model = affine_model(A, B_u, B_w, B_d, np.zeros(3))
    state = sn.GaussianSet(sn.Ellipsoid(np.zeros(3), psd(rng, 3, 3, 0.5)), np.eye(3))
    bias = sn.Ellipsoid([0.2], [[0.04]])
    _, value_only = predict_info(state, model, [0.1], np.eye(3), bias, jacobian_weight=0.0,
                              )
    _, weighted = predict_info(state, model, [0.1], np.eye(3), bias, jacobian_weight=5.0,
                            )
    for a, b in ((value_only.A, weighted.A), (value_only.B_d, weighted.B_d),
                 (value_only.centers, weighted.centers)):
        np.testing.assert_allclose(a, b, atol=1e-12)


@pytest.mark.parametrize("weight", [0.0, 1.0, 100.0])
def test_zero_heading_width_gives_the_exact_jacobian_heading_column(weight):
    # the start of the paper's run: no set-valued heading; bias fixed to a point so the
    # heading derivative is the same at every sample point
    state = SC.initial_set
    bias = sn.Ellipsoid([0.001], [[0.0]])
    for u in SC.inputs:
        _, info = predict_info(state, SC.model, u, SC.noise_cov, bias, jacobian_weight=weight,
                             points_per_axis=2)
        exact, _, _ = SC.model.jacobians(state.center, u, None, bias.center)
        np.testing.assert_allclose(info.A[0][:, 2], exact[:, 2], atol=1e-9)
        # independent check: the heading derivative of the robot's equations
        heading = state.center[2] + u + 0.001
        np.testing.assert_allclose(info.A[0][:2, 2], SC.step_size * np.array(
            [-np.sin(heading), np.cos(heading)]), atol=1e-9)


def test_zero_heading_width_with_a_bias_set_stays_close_to_the_jacobian():
    state = SC.initial_set
    _, info = predict_info(state, SC.model, 0.0, SC.noise_cov, SC.bias_set)
    exact, exact_d, _ = SC.model.jacobians(state.center, 0.0, None, [0.0])
    dmax = SC.parameters.bias_bound
    # the fit averages the derivative over the bias axis: deviation O(T d_max²)
    np.testing.assert_allclose(info.A[0][:, 2], exact[:, 2], atol=SC.step_size * dmax**2)
    np.testing.assert_allclose(info.B_d[0], exact_d, atol=SC.step_size * dmax**2)


def monte_carlo_enclosure(state, u, n_samples, rng, inflate):
    predicted, info = predict_info(state, SC.model, u, SC.noise_cov, SC.bias_set,
                                 inflate=inflate)
    means = state.mean_set.sample(n_samples, rng)
    biases = SC.bias_set.sample(n_samples, rng)
    truth = SC.model.step_batch(means, u, None, biases)  # the true nonlinear dynamics
    return np.mean(predicted.mean_set.contains(truth, tol=1e-12)), info


@pytest.mark.parametrize("heading_width_deg", [0.0, 1.0, 5.0])
def test_sampled_means_and_biases_land_in_the_predicted_mean_set(heading_width_deg):
    rng = np.random.default_rng(5)
    width = np.deg2rad(heading_width_deg)
    shape = np.diag([1e-4, 4e-5, width**2])
    shape[1, 2] = shape[2, 1] = 0.5 * np.sqrt(4e-5) * width
    state = sn.GaussianSet(sn.Ellipsoid([0.3, 0.1, 0.2], shape), SC.initial_set.cov)
    for u in (SC.inputs[0], SC.inputs[3]):
        rate, info = monte_carlo_enclosure(state, u, 10_000, rng, inflate=False)
        assert rate >= 0.999, (rate, info.residuals)
        rate_inflated, _ = monte_carlo_enclosure(state, u, 10_000, rng, inflate=True)
        assert rate_inflated == 1.0


def test_predicted_covariance_matches_the_noise_driven_spread():
    rng = np.random.default_rng(6)
    state = SC.initial_set
    u = SC.inputs[4]
    predicted = sn.predict(state, SC.model, u, SC.noise_cov, SC.bias_set)
    n_samples = 40_000
    x = rng.multivariate_normal(state.center, state.cov, size=n_samples)
    w = rng.multivariate_normal(np.zeros(3), SC.noise_cov, size=n_samples)
    spread = SC.model.step_batch(x, u, w, np.zeros((1, 1)))
    sample_cov = np.cov(spread.T)
    diag = np.diag(predicted.cov)
    standard_error = np.sqrt((np.outer(diag, diag) + predicted.cov**2) / n_samples)
    assert np.all(np.abs(sample_cov - predicted.cov) <= 5 * standard_error)


def test_batch_equals_a_loop_over_single_predictions():
    rng = np.random.default_rng(7)
    size = 12
    centers = rng.normal(size=(size, 3)) * 0.1
    shapes = np.stack([psd(rng, 3, rng.integers(1, 4), 0.01) for _ in range(size)])
    covs = np.stack([psd(rng, 3, 3, 0.01) for _ in range(size)])
    inputs = rng.choice(SC.inputs, size=(size, 1))
    batch = sn.predict_batch(centers, shapes, covs, inputs, SC.model, SC.noise_cov, SC.bias_set,
                             points_per_axis=2, inflate=True)
    for i in range(size):
        state = sn.GaussianSet(sn.Ellipsoid(centers[i], shapes[i]), covs[i])
        single, info = predict_info(state, SC.model, inputs[i], SC.noise_cov, SC.bias_set,
                                  points_per_axis=2, inflate=True)
        np.testing.assert_allclose(batch.centers[i], single.center, atol=1e-15)
        np.testing.assert_allclose(batch.shapes[i], single.mean_set.shape, atol=1e-15)
        np.testing.assert_allclose(batch.covs[i], single.cov, atol=1e-15)
        np.testing.assert_allclose(batch.A[i], info.A[0], atol=1e-15)
        np.testing.assert_allclose(batch.residuals[i], info.residuals[0], atol=1e-15)


def test_non_finite_result_raises_with_the_batch_index():
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    model = sn.Model(x, u, None, None, ca.sqrt(x) + u)
    centers = np.array([[1.0], [-1.0]])
    with pytest.raises(ValueError, match="batch index 1"):
        sn.predict_batch(centers, np.zeros((2, 1, 1)), np.zeros((2, 1, 1)), [0.0], model,
                         np.zeros((0, 0)), sn.Ellipsoid.zero_dimensional())


@settings(derandomize=True, deadline=None, max_examples=10)
@given(arrays(float, 3, elements=st.floats(-1, 1)), st.floats(1e-4, 3e-2),
       st.floats(0.0, 0.1))
def test_random_small_sets_enclose_sampled_truths(center, position_width, heading_width):
    rng = np.random.default_rng(8)
    shape = np.diag([position_width**2, (0.5 * position_width) ** 2, heading_width**2])
    state = sn.GaussianSet(sn.Ellipsoid(center, shape), SC.initial_set.cov)
    rate, _ = monte_carlo_enclosure(state, SC.inputs[1], 2000, rng, inflate=True)
    assert rate == 1.0


def test_bad_input_names_the_argument():
    s = SC.initial_set
    kw = {"model": SC.model, "noise_cov": SC.noise_cov, "bias_set": SC.bias_set}
    with pytest.raises(TypeError, match="state_set"):
        sn.predict(s.mean_set, u=0.0, **kw)
    with pytest.raises(TypeError, match="model"):
        sn.predict(s, object(), 0.0, SC.noise_cov, SC.bias_set)
    with pytest.raises(ValueError, match="u must have length 1"):
        sn.predict(s, u=[0.0, 1.0], **kw)
    with pytest.raises(ValueError, match="u contains NaN"):
        sn.predict(s, u=np.nan, **kw)
    with pytest.raises(ValueError, match="noise_cov must be positive"):
        sn.predict(s, SC.model, 0.0, -np.eye(3), SC.bias_set)
    with pytest.raises(ValueError, match="bias_set must have dimension 1"):
        sn.predict(s, SC.model, 0.0, SC.noise_cov, sn.Ellipsoid.point([0.0, 0.0]))
    with pytest.raises(TypeError, match="bias_set must be an Ellipsoid"):
        sn.predict(s, SC.model, 0.0, SC.noise_cov, 0.1)
    with pytest.raises(ValueError, match="points_per_axis"):
        sn.predict(s, u=0.0, points_per_axis=0, **kw)
    with pytest.raises(ValueError, match="jacobian_weight"):
        sn.predict(s, u=0.0, jacobian_weight=-1.0, **kw)
    with pytest.raises(ValueError, match="centers at batch index 0"):
        sn.predict_batch(np.full((1, 3), np.nan), np.zeros((1, 3, 3)), np.zeros((1, 3, 3)),
                         0.0, **kw)
    with pytest.raises(ValueError, match="shapes must have shape"):
        sn.predict_batch(np.zeros((2, 3)), np.zeros((1, 3, 3)), np.zeros((2, 3, 3)), 0.0, **kw)
    with pytest.raises(ValueError, match="inputs must have shape"):
        sn.predict_batch(np.zeros((2, 3)), np.zeros((2, 3, 3)), np.zeros((2, 3, 3)),
                         np.zeros((3, 1)), **kw)
