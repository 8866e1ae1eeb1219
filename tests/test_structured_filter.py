"""The structured set filter against independent computations.

Oracles: the support of an exact Minkowski sum computed term by term with the
Ellipsoid class and vertex enumeration (linear prediction); Monte Carlo members
propagated through the true nonlinear maps (prediction, update, drift);
noise-free plants whose truth must stay in the mean set; a general-purpose
optimizer for the combined gain.
"""

import itertools

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import minimize

import setnmpc as sn
from formulations.scenarios import paper_scenario
from formulations.scenarios.walking_robot import walking_robot_model
from setnmpc import Box, Constant, Drift, Ellipsotope, PerStep, StructuredSetFilter
from setnmpc.errors import DimensionError, InvalidInputError
from setnmpc.structured_prediction import update_structured


def _linear_model(a, b_u, b_w, b_d):
    n = a.shape[0]
    x, u = ca.SX.sym("x", n), ca.SX.sym("u", b_u.shape[1])
    w, d = ca.SX.sym("w", b_w.shape[1]), ca.SX.sym("d", b_d.shape[1])
    return sn.Model(x, u, w, d, ca.DM(a) @ x + ca.DM(b_u) @ u + ca.DM(b_w) @ w + ca.DM(b_d) @ d,
                    {"z": x[0]})


def _support_oracle(ms0, a_pows, bias, b_d, dirs):
    """h of A^k M0 ⊕ Σ_i A^i B_d E(d̂, D), each summand on its own."""
    verts = np.array(list(itertools.product([-1.0, 1.0], repeat=ms0.generators.shape[1])))
    ak = a_pows[-1]
    out = dirs @ (ak @ ms0.center)
    out += np.max((verts @ (ak @ ms0.generators).T) @ dirs.T, axis=0)
    for t in ms0.terms:
        out += sn.Ellipsoid(np.zeros(t.shape[0]), t @ t.T).affine(ak).support(dirs)
    zero = sn.Ellipsoid(np.zeros(bias.dim), bias.shape)   # the centre is in the offset
    for ai in a_pows[:-1]:
        out += zero.affine(ai @ b_d).support(dirs)
    return out


def test_linear_prediction_is_the_exact_minkowski_sum():
    rng = np.random.default_rng(0)
    a = np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.1], [0.05, 0.0, 0.98]])
    b_u, b_w = np.array([[0.0], [0.0], [0.1]]), np.eye(3)
    b_d = rng.normal(size=(3, 2))
    model = _linear_model(a, b_u, b_w, b_d)
    bias = sn.Ellipsoid([0.01, -0.02], np.diag([0.04, 0.01]))
    ms0 = Ellipsotope(rng.normal(size=3), 0.1 * rng.normal(size=(3, 2)),
                      [0.1 * rng.normal(size=(3, 3))])
    f = StructuredSetFilter(model, sn.GaussianSet(ms0, 1e-4 * np.eye(3)), 1e-6 * np.eye(3),
                            PerStep(bias), {"z": [[1e-4]]}, inflate=False, window=20)
    steps, u = 5, [0.3]
    for _ in range(steps):
        f.predict(u)
    dirs = rng.normal(size=(1000, 3))
    pows = [np.linalg.matrix_power(a, i) for i in range(steps + 1)]
    offset = sum(pows[i] @ (b_u @ np.asarray(u) + b_d @ bias.center) for i in range(steps))
    expect = _support_oracle(ms0, pows, bias, b_d, dirs) + dirs @ offset
    got = np.asarray(f.state.mean_set.support(dirs))
    assert np.max(np.abs(got - expect)) <= 1e-12 * np.max(np.abs(expect))
    # the ellipsoidal path's outer sums enclose, and are strictly larger somewhere
    s = sn.GaussianSet(ms0.bounding_ellipsoid(), 1e-4 * np.eye(3))
    for _ in range(steps):
        s = sn.predict_linear(s, a, b_u, u, b_w, 1e-6 * np.eye(3), b_d, bias)
    outer = s.mean_set.support(dirs)
    assert np.all(outer >= got - 1e-12) and np.max(outer - got) > 1e-3


def test_constant_error_keeps_its_bound_forever():
    a = np.array([[1.0, 0.1], [0.0, 1.0]])
    model = _linear_model(a, np.array([[0.0], [0.1]]), np.eye(2), np.array([[0.0], [0.1]]))
    start = sn.GaussianSet(sn.Ellipsoid(np.zeros(2), 1e-4 * np.eye(2)), 1e-6 * np.eye(2))
    f = StructuredSetFilter(model, start, 1e-8 * np.eye(2), Constant(Box([0.0], [0.2])),
                            {"z": [[1e-4]]}, inflate=False)
    for _ in range(10_000):
        f.predict([0.0])
    # the error state's row: exactly the bound, after 10⁴ predictions without information
    assert f._state.mean_set.half_widths()[2] == 0.2
    assert f._state.mean_set.center[2] == 0.0


def _pendulum():
    x, u, w, d = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("w", 2), ca.SX.sym("d")
    t = 0.05
    dyn = ca.vertcat(x[0] + t * x[1] + w[0], x[1] + t * (-ca.sin(x[0]) + u + d) + w[1])
    return sn.Model(x, u, w, d, dyn, {"angle": ca.sin(x[0])})


def test_noise_free_truth_with_a_constant_error_stays_in_the_mean_set():
    model = _pendulum()
    start = sn.GaussianSet(sn.Ellipsoid([0.3, 0.0], np.diag([0.01, 0.01])), np.zeros((2, 2)))
    f = StructuredSetFilter(model, start, np.zeros((2, 2)), Constant(Box([0.0], [0.3])),
                            {"angle": [[1e-6]]})
    x, bias = np.array([0.36, -0.05]), np.array([-0.3])     # a point of the set, the bound's end
    assert f.state.mean_set.contains(x)
    inside = []
    for k in range(2_000):
        u = [0.2 * np.sin(0.01 * k)]
        x = model.step(x, u, None, bias)
        f.predict(u)
        if k % 5 == 4:
            f.update(model.measure(x, "angle"), "angle")
        inside.append(bool(f.state.mean_set.contains(x, tol=1e-9)))
    assert all(inside)


def _walking_state(rng, constant=True):
    """A structured set over the walking robot's z = (x, y, φ, e_c) after a few steps."""
    sc = paper_scenario()
    errors = Constant(Box([0.0], [sc.parameters.bias_bound])) if constant else PerStep(sc.bias_set)
    f = StructuredSetFilter(sc.model, sc.initial_set, sc.noise_cov, errors,
                            {"ranges": sc.measurement_noise_cov})
    for k in range(1, 30):
        f.predict([rng.choice(sc.inputs)])
        if k % 7 == 0:
            f.update(np.linalg.norm(np.array([0.01 * k, 0.12]) - sc.landmarks, axis=1), "ranges")
    return sc, f


def _members(ms, n, rng):
    return np.vstack([ms.sample(n // 2, rng), ms.vertices(n - n // 2, rng)])


def _inside_by_support(ms, pts, rng, directions=1500):
    dirs = rng.normal(size=(directions, ms.dim))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    return np.all(pts @ dirs.T <= ms.support(dirs) + 1e-9, axis=1)


def test_nonlinear_prediction_encloses_monte_carlo_members():
    rng = np.random.default_rng(1)
    sc, f = _walking_state(rng)
    prior = f._state.mean_set
    u = [sc.inputs[0]]
    f.predict(u)
    post = f._state.mean_set
    z = _members(prior, 100_000, rng)
    nxt = sc.model.step_batch(z[:, :3], np.tile(u, (len(z), 1)), None, z[:, 3:])
    pts = np.column_stack([nxt, z[:, 3]])       # the constant error keeps its value
    assert np.all(_inside_by_support(post, pts, rng))
    assert np.all(post.contains(pts[:300], tol=1e-9))


def test_nonlinear_update_encloses_monte_carlo_members():
    rng = np.random.default_rng(2)
    sc, _ = _walking_state(rng)
    b = 0.03
    model = walking_robot_model(0.01, sc.landmarks, landmark_parameters=True)
    disc = sn.Ellipsoid(np.zeros(2), b * b * np.eye(2))
    f = StructuredSetFilter(model, sc.initial_set, sc.noise_cov, PerStep(sc.bias_set),
                            {"ranges": sc.measurement_noise_cov},
                            parameters=[Constant(disc) for _ in range(3)])
    for _ in range(20):
        f.predict([0.0])
    prior = f._state
    z_meas = np.linalg.norm(np.array([0.2, 0.13]) - sc.landmarks - 0.02, axis=1)
    post, gain = update_structured(prior, z_meas, ["ranges"], f._meas, f.layout,
                                   sc.measurement_noise_cov, None, "combined", 1.0, 1, 1.0,
                                   True, 10)
    members = _members(prior.mean_set, 100_000, rng)
    xs, ps = members[:, :3], members[:, 3:]
    h = np.stack([np.linalg.norm(xs[:, :2] - lm - ps[:, 2 * i:2 * i + 2], axis=1)
                  for i, lm in enumerate(sc.landmarks)], axis=1)
    moved = members + (z_meas - h) @ gain.T     # each member's mean through the true h
    assert np.allclose(gain[3:], 0.0)           # the offsets are considered, never estimated
    assert np.all(_inside_by_support(post.mean_set, moved, rng))


def test_drift_truth_stays_in_the_mean_set():
    rng = np.random.default_rng(3)
    sc = paper_scenario()
    dmax = sc.parameters.bias_bound
    rate = dmax / 30.0
    start = sn.GaussianSet(sc.initial_set.mean_set, np.zeros((3, 3)))
    for trial in range(4):
        f = StructuredSetFilter(sc.model, start, np.zeros((3, 3)),
                                Drift(Box([0.0], [dmax]), [rate]),
                                {"ranges": sc.measurement_noise_cov})
        x = sc.initial_set.mean_set.sample(1, rng)[0]
        d = rng.uniform(-dmax, dmax)
        for k in range(200):
            # a bang-bang drift at the full rate, reflected at the bound
            d = float(np.clip(d + rate * (1 if (k // (7 + trial)) % 2 else -1), -dmax, dmax))
            u = [rng.choice(sc.inputs)]
            x = sc.model.step(x, u, None, [d])
            f.predict(u)
            if k % 7 == 6:
                f.update(np.linalg.norm(x[:2] - sc.landmarks, axis=1), "ranges")
            ms = f.state.mean_set
            assert ms.project([0, 1]).contains(x[:2], tol=1e-9)
            assert abs(x[2] - ms.center[2]) <= ms.half_widths()[2] + 1e-9


def test_combined_gain_minimises_its_objective():
    rng = np.random.default_rng(4)
    sc, f = _walking_state(rng)
    state = f._state
    r = sc.measurement_noise_cov
    z = np.linalg.norm(np.array([0.3, 0.1]) - sc.landmarks, axis=1)
    lam = 0.7
    _post, gain = update_structured(state, z, ["ranges"], f._meas, f.layout, r, None,
                                   "combined", lam, 1, 1.0, False, 50)
    # rebuild H from the posterior: c' − c = K (z − h0) is not enough; refit through the
    # filter's own measurement model at the bounding ellipsoid centre by finite differences
    ms = state.mean_set
    n = f.layout.n
    spread, cov = ms.spread, state.cov
    rows = f.layout.measured_rows
    x0 = ms.center[rows]
    h0 = f._meas.measure(x0, "ranges")
    H = np.zeros((3, f.layout.size))
    H[:, rows] = f._meas.measure_batch(x0, "ranges")[1][0]

    def objective(flat):
        k = np.zeros((f.layout.size, 3))
        k[:n] = flat.reshape(n, 3)
        ikh = np.eye(f.layout.size) - k @ H
        c_post = ikh @ cov @ ikh.T + k @ r @ k.T
        s_post = ikh @ spread @ ikh.T
        return np.trace(c_post[:n, :n]) + lam * np.trace(s_post[:n, :n])

    best = minimize(objective, rng.normal(size=n * 3) * 0.1, method="BFGS",
                    options={"gtol": 1e-12, "maxiter": 10_000})
    assert h0.shape == (3,)
    # the fit's H over the bounding ellipsoid differs from the centre Jacobian only by the
    # curvature over the set: compare objectives, not matrices
    assert objective(gain[:n].ravel()) <= best.fun * (1 + 2e-2)


def test_landmark_bias_filter_only_keeps_the_estimate():
    """Truth feedback, no planner: the structured filter's heading stays inside 30°."""
    sc = paper_scenario(landmark_offset_bound=0.03, landmark_model="constant")
    for seed in range(3):
        rng = np.random.default_rng(seed)
        offsets = 0.03 * np.sqrt(rng.uniform(0, 1, 3))[:, None] * np.column_stack(
            [np.cos(a := rng.uniform(0, 2 * np.pi, 3)), np.sin(a)])
        f = sc.set_filter()
        x = sc.initial_set.sample(1, rng)[0]
        bias = rng.uniform(-1, 1) * sc.parameters.bias_bound
        inside = []
        for k in range(1, 301):
            u = min(sc.inputs, key=lambda v: abs(x[1] + 0.3 * np.sin(x[2] + v) - 0.1))
            x = sc.model.step(x, [u], rng.multivariate_normal(np.zeros(3), sc.noise_cov), [bias])
            f.predict([u])
            if k % 7 == 0:
                z = np.linalg.norm(x[:2] - sc.landmarks - offsets, axis=1)
                f.update(z + rng.normal(0, 0.01, 3), "ranges")
            inside.append(bool(f.state.confidence_set(3.0).project([0, 1]).contains(x[:2])))
        assert f.lost is None
        assert np.degrees(f.half_widths()[2]) < 20.0
        assert np.mean(inside) >= 0.999


def test_bad_input_is_refused_before_anything_runs():
    sc = paper_scenario()
    model = walking_robot_model(0.01, sc.landmarks, landmark_parameters=True)
    noise = {"ranges": sc.measurement_noise_cov}
    with pytest.raises(InvalidInputError) as info:
        StructuredSetFilter(model, sc.initial_set, sc.noise_cov, PerStep(sc.bias_set), noise)
    assert info.value.argument == "parameters"
    with pytest.raises(DimensionError) as info:
        StructuredSetFilter(sc.model, sc.initial_set, sc.noise_cov,
                            Constant(Box([0.0, 0.0], [1.0, 1.0])), noise)
    assert info.value.argument == "errors"
    with pytest.raises(DimensionError) as info:
        StructuredSetFilter(model, sc.initial_set, sc.noise_cov, PerStep(sc.bias_set), noise,
                            parameters=Constant(Box([0.0], [0.1])))
    assert info.value.argument == "parameters"
    for rate in (-1.0, np.inf, [0.1, 0.2]):
        with pytest.raises((InvalidInputError, DimensionError)) as info:
            Drift(Box([0.0], [1.0]), rate)
        assert info.value.argument == "rate"
    with pytest.raises(InvalidInputError) as info:
        StructuredSetFilter(sc.model, sc.initial_set, sc.noise_cov, PerStep(sc.bias_set), noise,
                            window=0)
    assert info.value.argument == "window"
