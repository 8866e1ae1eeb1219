"""Model: values and Jacobians against numpy formulas and finite differences, batches,
SX/MX agreement, pickling into a worker process, and bad input."""

from __future__ import annotations

import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import setnmpc as sn

T = 0.01
LANDMARKS = np.array([[0.0, 1.0], [1.5, 1.0]])


def robot(kind: type = ca.SX) -> sn.Model:
    x, u, w, d = kind.sym("x", 3), kind.sym("u"), kind.sym("w", 3), kind.sym("d")
    heading = x[2] + u + d
    a = ca.vertcat(x[0] + T * ca.cos(heading) + w[0], x[1] + T * ca.sin(heading) + w[1],
                   heading + w[2])
    ranges = ca.vertcat(*[ca.sqrt((x[0] - lx) ** 2 + (x[1] - ly) ** 2) for lx, ly in LANDMARKS])
    return sn.Model(x, u, w, d, a, {"ranges": ranges, "heading": x[2]}, name="robot")


def robot_numpy(x: np.ndarray, u: float, w: np.ndarray, d: float) -> np.ndarray:
    """The dynamics written out independently of CasADi."""
    h = x[2] + u + d
    return np.array([x[0] + T * np.cos(h) + w[0], x[1] + T * np.sin(h) + w[1], h + w[2]])


def central_difference(fun, point: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    cols = []
    for i in range(point.size):
        step = np.zeros(point.size)
        step[i] = eps
        cols.append((fun(point + step) - fun(point - step)) / (2 * eps))
    return np.column_stack(cols)


finite = st.floats(-2.0, 2.0, allow_nan=False)


@settings(derandomize=True, deadline=None, max_examples=30)
@given(st.lists(finite, min_size=3, max_size=3), finite, st.lists(finite, min_size=3,
                                                                   max_size=3), finite)
def test_step_and_jacobians_match_numpy_and_finite_differences(x, u, w, d):
    model = robot()
    x, w = np.array(x), np.array(w) * 1e-3
    d *= 0.01
    np.testing.assert_allclose(model.step(x, u, w, [d]), robot_numpy(x, u, w, d), atol=1e-14)
    a_x, a_d, a_w = model.jacobians(x, u, w, [d])
    np.testing.assert_allclose(a_x, central_difference(lambda v: robot_numpy(v, u, w, d), x),
                               atol=1e-8)
    np.testing.assert_allclose(a_d, central_difference(
        lambda v: robot_numpy(x, u, w, v[0]), np.array([d])), atol=1e-8)
    np.testing.assert_allclose(a_w, central_difference(lambda v: robot_numpy(x, u, v, d), w),
                               atol=1e-8)
    ranges = np.linalg.norm(x[:2] - LANDMARKS, axis=1)
    np.testing.assert_allclose(model.measure(x, "ranges"), ranges, atol=1e-14)
    _, jac = model.measure_batch(x, "ranges")
    fd = central_difference(lambda v: np.linalg.norm(v[:2] - LANDMARKS, axis=1), x)
    np.testing.assert_allclose(jac[0], fd, atol=1e-7)


def test_batched_calls_equal_single_calls_for_several_sizes():
    model = robot()
    rng = np.random.default_rng(1)
    for size in (1, 7, 64, 7, 65, 100):  # 7 again: from the cache; 65, 100: padded
        xs, us = rng.normal(size=(size, 3)), rng.normal(size=(size, 1))
        ds, ws = rng.normal(size=(size, 1)) * 0.01, rng.normal(size=(size, 3)) * 1e-3
        values, a_x, a_d, a_w = model.evaluate_batch(xs, us, ws, ds)
        np.testing.assert_allclose(model.step_batch(xs, us, ws, ds), values, atol=1e-15)
        for i in range(size):
            np.testing.assert_allclose(values[i], robot_numpy(xs[i], us[i, 0], ws[i], ds[i, 0]),
                                       atol=1e-14)
            single = model.jacobians(xs[i], us[i], ws[i], ds[i])
            for got, want in zip((a_x[i], a_d[i], a_w[i]), single, strict=True):
                np.testing.assert_allclose(got, want, atol=1e-15)
    values, a_x, _, _ = model.evaluate_batch(np.zeros((0, 3)), np.zeros((0, 1)))
    assert values.shape == (0, 3) and a_x.shape == (0, 3, 3)
    # one input broadcast to all points, w and d default to zero
    xs = rng.normal(size=(5, 3))
    np.testing.assert_allclose(model.step_batch(xs, 0.1)[3],
                               robot_numpy(xs[3], 0.1, np.zeros(3), 0.0), atol=1e-14)


@settings(derandomize=True, deadline=None, max_examples=50)
@given(st.integers(0, 100_000))
def test_padded_sizes_are_bounded_and_few(size):
    from setnmpc.model import EXACT_SIZES, padded_size

    padded = padded_size(size)
    assert size <= padded <= max(size * 1.25, EXACT_SIZES)
    low = 1 << max(size.bit_length() - 1, 0)  # the octave (low, 2 low] holding size
    if low >= EXACT_SIZES:
        assert len({padded_size(s) for s in range(low + 1, 2 * low + 1)}) <= 4


def test_sx_and_mx_models_agree():
    sx, mx = robot(ca.SX), robot(ca.MX)
    assert sx.is_sx and not mx.is_sx
    rng = np.random.default_rng(2)
    xs, us, ds = rng.normal(size=(9, 3)), rng.normal(size=(9, 1)), rng.normal(size=(9, 1))
    for got, want in zip(sx.evaluate_batch(xs, us, None, ds), mx.evaluate_batch(xs, us, None, ds),
                         strict=True):
        np.testing.assert_allclose(got, want, atol=1e-14)
    for got, want in zip(sx.measure_batch(xs, "ranges"), mx.measure_batch(xs, "ranges"),
                         strict=True):
        np.testing.assert_allclose(got, want, atol=1e-14)
    state = sn.GaussianSet(sn.Ellipsoid([0.0, 0.1, 0.2], np.diag([1e-4, 2e-4, 1e-5])),
                           np.diag([4e-4, 4e-4, 1e-4]))
    bias = sn.Ellipsoid([0.0], [[1e-5]])
    p_sx = sn.predict(state, sx, 0.03, 1e-8 * np.eye(3), bias)
    p_mx = sn.predict(state, mx, 0.03, 1e-8 * np.eye(3), bias)
    np.testing.assert_allclose(p_sx.mean_set.shape, p_mx.mean_set.shape, atol=1e-15)
    np.testing.assert_allclose(p_sx.cov, p_mx.cov, atol=1e-15)


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_pickle_round_trip_in_a_worker_process(kind):
    model = robot(kind)
    clone = pickle.loads(pickle.dumps(model))
    assert clone.measurement_names == model.measurement_names and clone.is_sx == model.is_sx
    rng = np.random.default_rng(3)
    xs, us = rng.normal(size=(6, 3)), rng.normal(size=(6, 1))
    np.testing.assert_array_equal(clone.step_batch(xs, us), model.step_batch(xs, us))
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        remote = pool.submit(sn.Model.evaluate_batch, model, xs, us).result(timeout=120)
        remote_ranges = pool.submit(sn.Model.measure_batch, model, xs, "ranges").result(120)
    for got, want in zip(remote, model.evaluate_batch(xs, us), strict=True):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(remote_ranges[0], model.measure_batch(xs, "ranges")[0])


def test_mx_model_without_noise_and_free_measurement_names():
    x, u = ca.MX.sym("x", 2), ca.MX.sym("u")
    model = sn.Model(x, u, None, None, x + u, {"range 0": x[0], "gps-1": x})
    clone = pickle.loads(pickle.dumps(model))
    np.testing.assert_allclose(clone.measure([1.0, 2.0], "gps-1"), [1.0, 2.0])
    np.testing.assert_allclose(model.step([1.0, 2.0], 1.0), [2.0, 3.0])
    assert clone.measurement_dim("range 0") == 1


def test_models_without_noise_or_bias_and_single_measurement():
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    model = sn.Model(x, u, None, None, ca.vertcat(x[1], -x[0] + u), x[0])
    assert (model.nw, model.nd, model.measurement_names) == (0, 0, ("z",))
    np.testing.assert_allclose(model.step([1.0, 2.0], 3.0), [2.0, 2.0])
    np.testing.assert_allclose(model.measure([1.0, 2.0]), [1.0])
    a_x, a_d, a_w = model.jacobians([1.0, 2.0], 0.0)
    np.testing.assert_allclose(a_x, [[0, 1], [-1, 0]])
    assert a_d.shape == (2, 0) and a_w.shape == (2, 0)


def test_bad_model_definitions_name_the_argument():
    x, u, w, d = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("w", 3), ca.SX.sym("d")
    good = x + ca.vertcat(u, w[0], d)
    with pytest.raises(ValueError, match="x must be a column"):
        sn.Model(ca.SX.sym("x", 3, 2), u, w, d, good)
    with pytest.raises(ValueError, match="dynamics must have 3 rows"):
        sn.Model(x, u, w, d, x[:2])
    with pytest.raises(ValueError, match=r"dynamics may depend on .* only; it depends on p"):
        sn.Model(x, u, w, d, x + ca.SX.sym("p"))
    with pytest.raises(ValueError, match=r"measurements\['r'\] may depend on the model "
                                         r"symbols x only; it depends on u"):
        sn.Model(x, u, w, d, good, {"r": x[0] + u})
    xm, um = ca.MX.sym("x", 3), ca.MX.sym("u")
    with pytest.raises(ValueError, match="it depends on p"):
        sn.Model(xm, um, None, None, xm + ca.MX.sym("p"))
    with pytest.raises(ValueError, match="measurements\\['r'\\] must be a column"):
        sn.Model(x, u, w, d, good, {"r": ca.horzcat(x[0], x[1])})
    with pytest.raises(TypeError, match="u must be a SX"):
        sn.Model(x, ca.MX.sym("u"), w, d, good)
    with pytest.raises(TypeError, match="dynamics must be a SX"):
        sn.Model(x, u, w, d, ca.MX.sym("a", 3))
    with pytest.raises(TypeError, match="x must be a CasADi"):
        sn.Model(np.zeros(3), u, w, d, good)
    with pytest.raises(ValueError, match="u must be purely symbolic"):
        sn.Model(x, 2 * u, w, d, good)
    with pytest.raises(TypeError, match="measurements must be"):
        sn.Model(x, u, w, d, good, 3.0)


def test_bad_evaluation_arguments_name_the_argument():
    model = robot()
    with pytest.raises(ValueError, match="x contains NaN"):
        model.step([0.0, np.nan, 0.0], 0.0)
    with pytest.raises(ValueError, match="x must have shape"):
        model.step([0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="d must have 1 or 4 rows"):
        model.step_batch(np.zeros((4, 3)), 0.0, None, np.zeros((3, 1)))
    with pytest.raises(TypeError, match="u must be an array"):
        model.step(np.zeros(3), "left")
    with pytest.raises(ValueError, match="unknown measurement 'gps'"):
        model.measure(np.zeros(3), "gps")
    with pytest.raises(ValueError, match="name is required"):
        model.measure(np.zeros(3))
