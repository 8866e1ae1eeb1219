"""Model(p=...): measurement parameters, checked against finite differences and h(x, 0)."""

import casadi as ca
import numpy as np
import pytest

from setnmpc import Model
from setnmpc.errors import InvalidInputError, InvalidTypeError


def _model(kind):
    x, u, w = kind.sym("x", 2), kind.sym("u", 1), kind.sym("w", 2)
    d, p = kind.sym("d", 0), kind.sym("p", 2)
    ranges = {"r": ca.sqrt((x[0] - 1 - p[0]) ** 2 + (x[1] - p[1]) ** 2), "a": x[0]}
    return Model(x, u, w, d, x + ca.vertcat(u, u) + w, ranges, p=p)


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_parametric_measurement_matches_finite_differences(kind):
    m = _model(kind)
    rng = np.random.default_rng(3)
    x, p = rng.normal(size=(5, 2)), 0.05 * rng.normal(size=(5, 2))

    def r(xi, pi):   # the formula written out independently
        return np.hypot(xi[0] - 1 - pi[0], xi[1] - pi[1])

    values, jac_x, jac_p = m.measure_parametric_batch(x, p, "r")
    assert m.n_parameters == 2
    eps = 1e-6
    for k in range(5):
        assert values[k, 0] == pytest.approx(r(x[k], p[k]), abs=1e-14)
        for i in range(2):
            e = eps * np.eye(2)[i]
            fd_x = (r(x[k] + e, p[k]) - r(x[k] - e, p[k])) / (2 * eps)
            fd_p = (r(x[k], p[k] + e) - r(x[k], p[k] - e)) / (2 * eps)
            assert jac_x[k, 0, i] == pytest.approx(fd_x, abs=1e-8)
            assert jac_p[k, 0, i] == pytest.approx(fd_p, abs=1e-8)
    # every ordinary path sees the nominal parameter p = 0
    plain, _ = m.measure_batch(x, "r")
    np.testing.assert_allclose(plain[:, 0], [r(xi, np.zeros(2)) for xi in x], atol=1e-14)
    # a measurement that does not use p has a zero parameter Jacobian
    assert not np.any(m.measure_parametric_batch(x, p, "a")[2])


def test_a_parameter_must_be_a_symbol_of_the_models_kind():
    x, u, w, d = (ca.SX.sym(n, k) for n, k in (("x", 2), ("u", 1), ("w", 2), ("d", 0)))
    with pytest.raises((InvalidTypeError, InvalidInputError)) as err:
        Model(x, u, w, d, x + w, {"r": x[0]}, p=ca.MX.sym("p", 1))
    assert err.value.argument == "p"
    with pytest.raises((InvalidTypeError, InvalidInputError)) as err:
        Model(x, u, w, d, x + w, {"r": x[0]}, p=2 * ca.SX.sym("p", 1))
    assert err.value.argument == "p"


@pytest.mark.parametrize("method", ["rk4", "cvodes"])
def test_from_ode_parameters_in_the_measurements_are_measurement_parameters(method):
    """p used by the measurements only: h(x, p) (against the formula), not part of d;
    a structured filter binds it with a learned Constant and learns it."""
    import setnmpc as sn

    x, u, w, d, p = (ca.SX.sym(n, k) for n, k in (("x", 2), ("u", 1), ("w", 2), ("d", 1),
                                                   ("p", 1)))
    rhs = ca.vertcat(x[1], u + d) + w
    m = Model.from_ode(x, u, w, d, rhs, 0.1, {"z": ca.vertcat(x[0] + p, x[1])}, p=p,
                       method=method)
    assert m.n_parameters == 1 and m.nd == 1
    assert m.parameter_slice == slice(1, 1)
    xs, ps = np.array([[0.3, -0.2]]), np.array([[0.05]])
    values, _, jac_p = m.measure_parametric_batch(xs, ps, "z")
    np.testing.assert_allclose(values[0], [0.35, -0.2], atol=1e-12)
    np.testing.assert_allclose(jac_p[0], [[1.0], [0.0]], atol=1e-12)
    # x₁'s start known to 1 mm: otherwise it and p are one unknown (z₁ = x₁ + p)
    init = sn.GaussianSet(sn.Ellipsoid(np.zeros(2), np.diag([1e-6, 0.01])), 1e-6 * np.eye(2))
    filt = sn.StructuredSetFilter(m, init, 1e-6 * np.eye(2),
                                  sn.PerStep(sn.Ellipsoid([0.0], [[1e-6]])), 1e-6 * np.eye(2),
                                  parameters=sn.Constant(sn.Box([0.0], [0.1]), learn=True))
    truth, offset = np.zeros(2), 0.04
    for k in range(12):
        truth = m.step(truth, [np.sin(k)], None, [0.0])
        filt.predict([np.sin(k)])
        filt.update(np.array([truth[0] + offset, truth[1]]))
    learned = filt.constant_set(0)
    assert learned.contains([offset], tol=1e-12)
    assert learned.half_widths()[0] < 0.5 * 0.1         # learned, not carried


def test_from_ode_parameter_in_rhs_and_measurements_is_refused():
    x, u, w, d, p = (ca.SX.sym(n, k) for n, k in (("x", 1), ("u", 1), ("w", 1), ("d", 1),
                                                   ("p", 1)))
    with pytest.raises(InvalidInputError) as info:
        Model.from_ode(x, u, w, d, u + p + w, 0.1, x + p, p=p)
    assert info.value.argument == "p"


def test_from_ode_parameter_in_rhs_only_is_appended_to_d():
    x, u, w, d, p = (ca.SX.sym(n, k) for n, k in (("x", 1), ("u", 1), ("w", 1), ("d", 1),
                                                   ("p", 1)))
    m = Model.from_ode(x, u, w, d, u + p + w, 0.1, x, p=p)
    assert m.nd == 2 and m.n_parameters == 0 and m.parameter_slice == slice(1, 2)
