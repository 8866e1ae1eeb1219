"""Filters on the walking robot over whole runs: enclosure of a noise-free truth, 3σ
coverage with noise, bias convergence of the augmented EKF, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import setnmpc as sn
from formulations.scenarios import paper_scenario

SC = paper_scenario()
PAR = SC.parameters
STEPS = 300


def steering(rng: np.random.Generator, state: np.ndarray) -> float:
    """A random walk along the wall: random inputs, pulled back towards heading 0."""
    u = rng.choice(SC.inputs) * 0.5 - 0.3 * state[2]
    return float(np.clip(u, SC.inputs[0], SC.inputs[-1]))


def run_filter(seed: int, noisy: bool, steps: int = STEPS, **options):
    """Simulate the true plant with a constant bias in its bound; filter it with a set of
    densities. Returns flags (true state in the predicted and in the updated mean set;
    true position in the mean set ⊕ 3σ) and whether every shape stayed symmetric PSD."""
    rng = np.random.default_rng(seed)
    bias = rng.uniform(-1.0, 1.0) * PAR.bias_bound
    truth = SC.initial_set.mean_set.sample(1, rng)[0]
    if noisy:
        truth = truth + rng.multivariate_normal(np.zeros(3), SC.initial_set.cov)
    flt = sn.SetOfDensitiesFilter(SC.model, SC.initial_set, SC.noise_cov, SC.bias_set,
                                  {"ranges": SC.measurement_noise_cov}, **options)
    in_set, in_3sigma, psd_ok = [], [], True
    for k in range(steps):
        u = steering(rng, flt.state.center)
        w = rng.multivariate_normal(np.zeros(3), SC.noise_cov) if noisy else None
        truth = SC.model.step(truth, u, w, [bias])
        predicted = flt.predict(u)
        in_set.append(bool(predicted.mean_set.contains(truth, tol=1e-9)))
        if (k + 1) % SC.measurement_period == 0:
            z = SC.model.measure(truth, "ranges")
            if noisy:
                z = z + rng.normal(size=z.size) * PAR.range_sigma
            flt.update(z, "ranges")
        state = flt.state
        in_set.append(bool(state.mean_set.contains(truth, tol=1e-9)))
        in_3sigma.append(bool(state.confidence_set(3.0).project([0, 1]).contains(truth[:2])))
        for mat in (state.mean_set.shape, state.cov):
            psd_ok &= bool(np.allclose(mat, mat.T, atol=0) and np.linalg.eigvalsh(mat)[0] >= 0)
    return np.array(in_set), np.array(in_3sigma), psd_ok


@pytest.mark.parametrize("options", [{"gain": "kalman", "inflate": True},
                                     {"gain": "combined", "lam": 1.0, "inflate": False}],
                         ids=["kalman-inflated", "combined"])
def test_noise_free_truth_stays_in_the_mean_set_over_whole_runs(options):
    for seed in range(4):
        in_set, _, psd_ok = run_filter(seed, noisy=False, **options)
        assert in_set.all(), (seed, np.flatnonzero(~in_set)[:5])
        assert psd_ok


def test_noisy_run_keeps_the_true_position_within_three_sigma():
    in_3sigma_all = []
    for seed in range(3):
        _, in_3sigma, psd_ok = run_filter(100 + seed, noisy=True, steps=400)
        assert psd_ok
        in_3sigma_all.append(in_3sigma)
    assert np.mean(np.concatenate(in_3sigma_all)) >= 0.99


def run_ekf(seed: int, bias_walk: float, steps: int):
    rng = np.random.default_rng(seed)
    bias = 0.8 * PAR.bias_bound * (1 if seed % 2 else -1)
    truth = SC.start_state + rng.multivariate_normal(np.zeros(3), SC.initial_set.cov)
    ekf = sn.BiasAugmentedEKF(SC.model, SC.start_state,
                              SC.initial_set.cov + SC.initial_set.mean_set.shape, SC.noise_cov,
                              [0.0], [[PAR.bias_bound**2 / 3]], bias_walk,
                              SC.measurement_noise_cov)
    errors = []
    for k in range(steps):
        u = steering(rng, ekf.state_mean)
        truth = SC.model.step(truth, u, rng.multivariate_normal(np.zeros(3), SC.noise_cov),
                              [bias])
        ekf.predict(u)
        if (k + 1) % SC.measurement_period == 0:
            z = SC.model.measure(truth, "ranges") + rng.normal(size=3) * PAR.range_sigma
            ekf.update(z, "ranges")
        errors.append(ekf.bias_mean[0] - bias)
        assert np.allclose(ekf.cov, ekf.cov.T) and np.linalg.eigvalsh(ekf.cov)[0] > 0
    return np.abs(errors) / PAR.bias_bound, ekf


def test_bias_augmented_ekf_converges_to_a_constant_bias():
    for seed in range(2):
        errors, ekf = run_ekf(seed, 0.01 * PAR.bias_bound, steps=600)
        assert errors[-100:].mean() < 0.2 < errors[:10].mean()
        assert ekf.as_gaussian_set().mean_set.rank == 0
    # with the scenario's faster random walk the estimate stays consistent with its σ
    errors, ekf = run_ekf(3, SC.ekf_bias_sigma, steps=400)
    assert errors[-1] * PAR.bias_bound < 3 * np.sqrt(ekf.cov[3, 3])


def _linear_sensor_model():
    """x⁺ = A x + B_u u + w + B_d d with two sensors, "gps" (2 rows, with a bias bound in
    the test) and "compass" (1 row, none): linear, so the fitted models are exact."""
    import casadi as ca

    x, u, w, d = (ca.SX.sym(n, k) for n, k in (("x", 3), ("u", 1), ("w", 3), ("d", 1)))
    a = np.array([[1.0, 0.0, 0.1], [0.0, 1.0, 0.2], [0.0, 0.0, 0.9]])
    b_u, b_d = np.array([0.0, 0.1, 0.5]), np.array([0.05, 0.0, 1.0])
    h_gps = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]])
    h_compass = np.array([[0.2, 0.0, 1.0]])
    model = sn.Model(x, u, w, d, ca.mtimes(ca.DM(a), x) + ca.DM(b_u) * u + w + ca.DM(b_d) * d,
                     {"gps": ca.mtimes(ca.DM(h_gps), x),
                      "compass": ca.mtimes(ca.DM(h_compass), x)})
    return model, a, b_u, b_d, h_gps, h_compass


def _trace_sum(x1, x2):
    """The trace-optimal outer Minkowski sum, written out (DESIGN §1)."""
    p = np.sqrt(np.trace(x1)) / np.sqrt(np.trace(x2))
    return (1 + 1 / p) * x1 + (1 + p) * x2


def test_filter_with_measurement_bias_and_several_names():
    model, a, b_u, b_d, h_gps, h_compass = _linear_sensor_model()
    rng = np.random.default_rng(3)
    f, g = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    c, x_shape, cov = rng.normal(size=3), 0.01 * f @ f.T, 0.01 * g @ g.T + 1e-3 * np.eye(3)
    r_gps, r_compass = np.diag([0.02, 0.03]), np.array([[0.05]])
    rs_gps = np.array([[4e-3, 1e-3], [1e-3, 2e-3]])
    noise_cov, bias = np.diag([1e-3, 2e-3, 5e-4]), sn.Ellipsoid([0.3], [[0.04]])
    flt = sn.SetOfDensitiesFilter(model, sn.GaussianSet(sn.Ellipsoid(c, x_shape), cov),
                                  noise_cov, bias, {"gps": r_gps, "compass": r_compass},
                                  measurement_bias={"gps": rs_gps}, gain="kalman")
    # both sensors at once, compass first: z, H, R and R_s stacked in that order
    z = np.array([0.4, 1.1, -0.7])
    post = flt.update(z, ["compass", "gps"])
    h = np.vstack([h_compass, h_gps])
    r = np.block([[r_compass, np.zeros((1, 2))], [np.zeros((2, 1)), r_gps]])
    r_s = np.block([[np.zeros((1, 1)), np.zeros((1, 2))], [np.zeros((2, 1)), rs_gps]])
    k = cov @ h.T @ np.linalg.inv(h @ cov @ h.T + r)
    ikh = np.eye(3) - k @ h
    c1 = c + k @ (z - h @ c)
    x1 = _trace_sum(ikh @ x_shape @ ikh.T, k @ r_s @ k.T)
    cov1 = ikh @ cov @ ikh.T + k @ r @ k.T
    np.testing.assert_allclose(post.center, c1, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(post.mean_set.shape, x1, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(post.cov, cov1, rtol=1e-9, atol=1e-14)
    # the compass alone: no bias bound, so X' = (I−KH) X (I−KH)ᵀ exactly
    k2 = cov1 @ h_compass.T @ np.linalg.inv(h_compass @ cov1 @ h_compass.T + r_compass)
    ikh2 = np.eye(3) - k2 @ h_compass
    post2 = flt.update([0.2], "compass")
    np.testing.assert_allclose(post2.center, c1 + k2 @ ([0.2] - h_compass @ c1),
                               rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(post2.mean_set.shape, ikh2 @ x1 @ ikh2.T, rtol=1e-9, atol=1e-14)
    # a prediction of the linear model: exact but for the outer sum; the fit residual is 0
    pred = flt.predict([0.25])
    x2, cov2 = post2.mean_set.shape, post2.cov
    np.testing.assert_allclose(pred.center, a @ post2.center + b_u * 0.25 + b_d * 0.3,
                               rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(pred.mean_set.shape,
                               _trace_sum(a @ x2 @ a.T, 0.04 * np.outer(b_d, b_d)),
                               rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(pred.cov, a @ cov2 @ a.T + noise_cov, rtol=1e-9, atol=1e-14)
    assert flt.last_residual < 1e-12


def test_the_filter_reports_the_fit_residual_of_its_prediction():
    """last_residual is the largest residual of the value-and-Jacobian fit over the axis
    points, recomputed by the independent numpy fit of tests/oracle_planner.py."""
    from tests import oracle_planner as oracle

    robot = oracle.Robot(PAR.step_size, SC.noise_cov, float(SC.bias_set.center[0]),
                         float(SC.bias_set.shape[0, 0]))
    rng = np.random.default_rng(4)
    f = rng.normal(size=(3, 3)) * np.array([[0.02], [0.02], [0.2]])
    start = sn.GaussianSet(sn.Ellipsoid(SC.start_state, f @ f.T), SC.initial_set.cov)
    flt = sn.SetOfDensitiesFilter(SC.model, start, SC.noise_cov, SC.bias_set,
                                  SC.measurement_noise_cov)
    for u in (0.05, -0.07):
        before = flt.state
        flt.predict(u)
        b, _, residual = oracle.fit(before.center, before.mean_set.shape, u, robot)
        assert residual > 1e-7                       # a curved fit: the residual is a number
        assert flt.last_residual == pytest.approx(residual, rel=1e-6)
        assert np.allclose(flt.state.center, b, rtol=0, atol=1e-12)


def test_bad_filter_arguments_name_them():
    with pytest.raises(TypeError, match="model"):
        sn.SetOfDensitiesFilter(None, SC.initial_set, SC.noise_cov, SC.bias_set,
                                SC.measurement_noise_cov)
    with pytest.raises(TypeError, match="initial_set"):
        sn.SetOfDensitiesFilter(SC.model, SC.initial_set.mean_set, SC.noise_cov, SC.bias_set,
                                SC.measurement_noise_cov)
    with pytest.raises(ValueError, match="measurement_noise\\['ranges'\\] must be positive"):
        sn.SetOfDensitiesFilter(SC.model, SC.initial_set, SC.noise_cov, SC.bias_set,
                                -SC.measurement_noise_cov)
    with pytest.raises(ValueError, match="measurement 'gps'"):
        sn.SetOfDensitiesFilter(SC.model, SC.initial_set, SC.noise_cov, SC.bias_set,
                                {"gps": np.eye(2)})
    with pytest.raises(ValueError, match="bias_random_walk"):
        sn.BiasAugmentedEKF(SC.model, SC.start_state, np.eye(3), SC.noise_cov, [0.0], [[1.0]],
                            [-1.0], SC.measurement_noise_cov)
    with pytest.raises(ValueError, match="initial_mean contains NaN"):
        sn.BiasAugmentedEKF(SC.model, [np.nan, 0, 0], np.eye(3), SC.noise_cov, [0.0], [[1.0]],
                            0.1, SC.measurement_noise_cov)
    ekf = sn.BiasAugmentedEKF(SC.model, SC.start_state, np.eye(3), SC.noise_cov, [0.0],
                              [[1.0]], 0.1, SC.measurement_noise_cov)
    with pytest.raises(ValueError, match="z must have length 3"):
        ekf.update([1.0, 2.0], "ranges")


def test_ekf_refuses_a_non_finite_estimate():
    """A model that returns NaN at the mean must not pass NaN states on silently."""
    import casadi as ca

    x, u, d = ca.SX.sym("x", 1), ca.SX.sym("u"), ca.SX.sym("d")
    model = sn.Model(x, u, None, d, ca.sqrt(x - 1.0) + u + d, {"z": x})
    ekf = sn.BiasAugmentedEKF(model, [0.0], [[1.0]], np.zeros((0, 0)), [0.0], [[0.1]],
                              0.01, [[0.1]])
    with pytest.raises(ValueError, match="non-finite estimate"):
        ekf.predict([0.0])
    assert np.all(np.isfinite(ekf.mean))


def test_contains_refuses_a_nan_tolerance():
    from formulations import HalfPlane

    e = sn.Ellipsoid([0.0, 0.0], np.eye(2))
    for bad in (float("nan"), -1.0, float("inf")):
        with pytest.raises(ValueError, match="tol must be a finite number"):
            e.contains([0.0, 0.0], tol=bad)
        with pytest.raises(ValueError, match="tol must be a finite number"):
            HalfPlane([0.0, 1.0], 0.0).contains([0.0, 0.0], tol=bad)
