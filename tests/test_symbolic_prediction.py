"""``predict_batch(inflate=False)`` runs one CasADi function per set; the numpy path is its oracle.

The compiled prediction (``setnmpc.prediction.compiled``) re-states the numpy
oracle (``setnmpc.prediction.reference.predict_reference``: axis points, mapped dynamics and
Jacobians, ``fit_affine``, sandwiches, outer sum) operation by operation; both are
checked here on random sets, singular ones included, and against Monte Carlo in
``tests/test_prediction_nonlinear.py``.
"""

import casadi as ca
import numpy as np
import pytest

import setnmpc as sn
from formulations.scenarios import paper_scenario
from setnmpc.cache import Cache
from setnmpc.prediction import compiled
from setnmpc.prediction.compiled import mapped_prediction
from setnmpc.prediction.reference import predict_reference
from setnmpc.prediction.symbolic import NotSymbolic
from tests.test_level_kernel import _Square

FIELDS = ("centers", "shapes", "covs", "A", "B_d", "B_w")


def _sets(rng, count=40):
    c = np.column_stack([rng.uniform(0, 3, count), rng.uniform(-0.1, 0.4, count),
                         rng.uniform(-0.5, 0.5, count)])
    f = rng.standard_normal((count, 3, 3)) * np.array([0.03, 0.02, 0.05])
    x = f @ np.swapaxes(f, 1, 2)
    x[0] = np.diag([1e-4, 0.0, 4e-4])          # a zero semi-axis
    x[1] = np.zeros((3, 3))                    # a point
    g = rng.standard_normal((count, 3, 3)) * 0.01
    return c, x, g @ np.swapaxes(g, 1, 2), rng.uniform(-0.07, 0.07, (count, 1))


@pytest.mark.parametrize("inflate", [False, True])
@pytest.mark.parametrize(("m", "weight"), [(1, 1.0), (2, 1.0), (3, 0.5), (1, 0.0)])
def test_symbolic_prediction_equals_the_numpy_path(m, weight, inflate):
    sc = paper_scenario()
    c, x, cov, u = _sets(np.random.default_rng(m + int(10 * weight)))
    got = sn.predict_batch(c, x, cov, u, sc.model, sc.noise_cov, sc.bias_set,
                           points_per_axis=m, jacobian_weight=weight, inflate=inflate)
    want = predict_reference(c, x, cov, u, sc.model, np.asarray(sc.noise_cov),
                             sc.bias_set, m, weight, inflate)
    for name in FIELDS:
        ref = getattr(want, name)
        np.testing.assert_allclose(getattr(got, name), ref, rtol=1e-12,
                                   atol=1e-14 * np.max(np.abs(ref)), err_msg=name)
    # residuals and remainder bounds are differences of nearly equal numbers:
    # their round-off is relative to the values, not to themselves
    scale = np.max(np.abs(c))
    np.testing.assert_allclose(got.residuals, want.residuals, rtol=0, atol=1e-12 * scale)
    if inflate:
        assert np.any(want.remainders > 1e-7)             # the bounds are exercised
        np.testing.assert_allclose(got.remainders, want.remainders, rtol=0,
                                   atol=1e-12 * scale)
    else:
        assert got.remainders is None


def test_predict_uses_the_same_function_and_checks_its_arguments():
    sc = paper_scenario()
    s = sc.initial_set
    one = sn.predict(s, sc.model, [0.02], sc.noise_cov, sc.bias_set, inflate=False)
    batch = predict_reference(s.center[None], s.mean_set.shape[None], s.cov[None],
                              np.array([[0.02]]), sc.model, np.asarray(sc.noise_cov),
                              sc.bias_set, 1, 1.0, False)
    np.testing.assert_allclose(one.center, batch.centers[0], rtol=1e-13)
    np.testing.assert_allclose(one.mean_set.shape, batch.shapes[0], rtol=1e-12, atol=1e-20)
    with pytest.raises(sn.InvalidInputError, match="noise_cov"):
        sn.predict(s, sc.model, [0.0], -np.eye(3), sc.bias_set, inflate=False)
    with pytest.raises(sn.DimensionError, match="u"):
        sn.predict(s, sc.model, [0.0, 1.0], sc.noise_cov, sc.bias_set, inflate=False)


def test_a_python_callback_in_the_model_is_evaluated_through_it():
    x, u, w, d = (ca.MX.sym(n) for n in "xuwd")
    square = _Square()                      # kept alive: the model calls it
    model = sn.Model(x, u, w, d, x + 0.1 * square(x) + u + w + d)
    assert mapped_prediction(model, 1, 1.0) is not None
    state = sn.GaussianSet(sn.Ellipsoid([1.0], [[1e-2]]), [[1e-3]])
    out = sn.predict(state, model, [0.2], [[1e-4]], sn.Ellipsoid([0.0], [[1e-4]]),
                     inflate=False)
    # x + 0.1 x² + u + d over the axis points x = 1 ± 0.1, d = ±0.01: b is their mean
    vals = [1.0 + 0.1 + 0.2, 1.1 + 0.121 + 0.2, 0.9 + 0.081 + 0.2, 1.3 + 0.01, 1.3 - 0.01]
    assert out.center[0] == pytest.approx(np.mean(vals), rel=1e-12)


def test_a_model_without_an_sx_form_takes_the_numpy_path(monkeypatch):
    sc = paper_scenario()
    model = sc.model

    def no_sx(*_args):
        raise NotSymbolic("no SX form")

    monkeypatch.setattr(compiled, "prediction_node", no_sx)
    monkeypatch.setattr(compiled, "_NODES", Cache("test", 4))
    monkeypatch.setattr(compiled, "dynamics_sx", no_sx)
    monkeypatch.setattr(compiled, "_INFLATED", Cache("test", 4))
    assert mapped_prediction(model, 2, 1.0) is None
    assert compiled.mapped_inflated(model, 2, 1.0) is None
    c, x, cov, u = _sets(np.random.default_rng(0), 5)
    for inflate in (False, True):
        out = sn.predict_batch(c, x, cov, u, model, sc.noise_cov, sc.bias_set,
                               points_per_axis=2, inflate=inflate)
        want = predict_reference(c, x, cov, u, model, np.asarray(sc.noise_cov),
                                 sc.bias_set, 2, 1.0, inflate)
        np.testing.assert_array_equal(out.shapes, want.shapes)
