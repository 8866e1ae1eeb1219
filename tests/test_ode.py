"""Model.from_ode: the integrated map against scipy's solve_ivp, Jacobians against
finite differences of that independent map, parameters, pickling and bad input."""

from __future__ import annotations

import pickle

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from setnmpc import InvalidInputError, InvalidTypeError, Model, OdeModel

DT = 0.2


def pendulum_rhs(state, u, w, d, p):
    """A damped pendulum with a torque input, a torque bias d and a gravity parameter p."""
    angle, rate = state[0], state[1]
    return [rate + w[0], -p[0] * np.sin(angle) - 0.3 * rate + u[0] + d[0] + w[1]]


def symbols(kind=ca.SX):
    x, u, w, d, p = (kind.sym("x", 2), kind.sym("u"), kind.sym("w", 2), kind.sym("d"),
                     kind.sym("p"))
    rhs = ca.vertcat(*pendulum_rhs(ca.vertsplit(x), [u], ca.vertsplit(w), [d], [p]))
    return x, u, w, d, p, rhs


def pendulum(method="rk4", substeps=4, kind=ca.SX, **options):
    x, u, w, d, p, rhs = symbols(kind)
    if method != "rk4":
        options.setdefault("integrator_options", {"abstol": 1e-12, "reltol": 1e-12})
    return Model.from_ode(x, u, w, d, rhs, DT, {"angle": x[0]}, p=p, method=method,
                          substeps=substeps, parameter_names=["gravity"], **options)


def scipy_step(x, u, w, dp):
    """x(Δt) by scipy's DOP853 at tight tolerance (u, w, d, p held)."""
    sol = solve_ivp(lambda t, s: pendulum_rhs(s, u, w, dp[:1], dp[1:]), (0.0, DT), x,
                    method="DOP853", rtol=1e-12, atol=1e-12)
    return sol.y[:, -1]


POINTS = [(np.array([0.4, -0.2]), np.array([0.3]), np.array([0.05, -0.1]), np.array([0.1, 9.81])),
          (np.array([2.5, 1.5]), np.array([-1.0]), np.zeros(2), np.array([-0.2, 4.0]))]


@pytest.mark.parametrize(("method", "substeps", "tol"),
                         [("rk4", 4, 1e-4), ("rk4", 40, 1e-8), ("cvodes", 4, 1e-8),
                          ("idas", 4, 1e-8)])
def test_step_matches_solve_ivp(method, substeps, tol):
    model = pendulum(method, substeps)
    for x, u, w, dp in POINTS:
        np.testing.assert_allclose(model.step(x, u, w, dp), scipy_step(x, u, w, dp), atol=tol)


def test_rk4_error_falls_with_the_fourth_power_of_the_step():
    x, u, w, dp = POINTS[1]
    exact = scipy_step(x, u, w, dp)
    errors = [np.linalg.norm(pendulum("rk4", k).step(x, u, w, dp) - exact) for k in (4, 8)]
    assert 12.0 < errors[0] / errors[1] < 20.0   # 2⁴ = 16 for a fourth-order method


def test_trajectory_matches_solve_ivp():
    model = pendulum("rk4", 40)
    x = np.array([0.4, 0.0])
    dp = np.array([0.05, 9.81])
    inputs = np.sin(np.arange(25) * 0.4)
    sol_x = x.copy()
    for u in inputs:
        x = model.step(x, [u], None, dp)
        sol_x = scipy_step(sol_x, [u], [0.0, 0.0], dp)
    np.testing.assert_allclose(x, sol_x, atol=1e-7)


@pytest.mark.parametrize("method", ["rk4", "cvodes"])
def test_jacobians_match_finite_differences_of_solve_ivp(method):
    model = pendulum(method, 40)
    x, u, w, dp = POINTS[0]
    a_x, a_d, a_w = model.jacobians(x, u, w, dp)
    h = 1e-5

    def fd(arg_index, size):
        cols = []
        for i in range(size):
            args_p = [np.array(a, dtype=float) for a in (x, u, w, dp)]
            args_m = [a.copy() for a in args_p]
            args_p[arg_index][i] += h
            args_m[arg_index][i] -= h
            cols.append((scipy_step(*args_p) - scipy_step(*args_m)) / (2 * h))
        return np.column_stack(cols)

    np.testing.assert_allclose(a_x, fd(0, 2), atol=1e-6)
    np.testing.assert_allclose(a_w, fd(2, 2), atol=1e-6)
    np.testing.assert_allclose(a_d, fd(3, 2), atol=1e-6)


def test_kinds_and_parameters():
    rk4, cvodes = pendulum("rk4"), pendulum("cvodes")
    assert isinstance(rk4, OdeModel) and rk4.is_sx and not cvodes.is_sx
    assert rk4.nd == 2 and rk4.parameter_slice == slice(1, 2)
    assert rk4.parameter_names == ("gravity",) and rk4.dt == DT and rk4.method == "rk4"
    assert pendulum("rk4", kind=ca.MX).is_sx is False
    # the batched path agrees with one point at a time
    xs = np.array([p[0] for p in POINTS])
    ds = np.array([p[3] for p in POINTS])
    batch = cvodes.step_batch(xs, [0.1], None, ds)
    np.testing.assert_allclose(batch[1], cvodes.step(xs[1], [0.1], None, ds[1]), atol=1e-12)


def test_parameter_only_model_and_pickling():
    x, u, w, d, p, rhs = symbols()
    model = Model.from_ode(x, u, w, d, rhs, DT, p=p, method="cvodes")
    clone = pickle.loads(pickle.dumps(model))
    assert isinstance(clone, OdeModel) and clone.parameter_slice == model.parameter_slice
    assert clone.parameter_names == ("p_0",)
    point = POINTS[0]
    np.testing.assert_allclose(clone.step(*point), model.step(*point), atol=1e-12)


def test_additive_noise_is_added_after_the_step():
    x, u, _, d, p, _ = symbols()
    w = ca.SX.sym("w", 2)
    rhs = ca.vertcat(x[1], -p * ca.sin(x[0]) - 0.3 * x[1] + u + d)
    model = Model.from_ode(x, u, w, d, rhs, DT, p=p, noise="additive", substeps=40)
    xs, us, ws, dp = POINTS[0]
    np.testing.assert_allclose(model.step(xs, us, ws, dp),
                               scipy_step(xs, us, [0.0, 0.0], dp) + ws, atol=1e-8)
    np.testing.assert_allclose(model.jacobians(xs, us, ws, dp)[2], np.eye(2), atol=1e-14)


@pytest.mark.parametrize(("change", "argument", "error"), [
    ({"rhs": "short"}, "rhs", InvalidInputError),
    ({"rhs": "undeclared"}, "rhs", InvalidInputError),
    ({"dt": 0.0}, "dt", InvalidInputError),
    ({"dt": -0.1}, "dt", InvalidInputError),
    ({"dt": float("nan")}, "dt", InvalidInputError),
    ({"dt": "0.1"}, "dt", InvalidTypeError),
    ({"substeps": 0}, "substeps", InvalidInputError),
    ({"substeps": 2.0}, "substeps", InvalidTypeError),
    ({"method": "euler"}, "method", InvalidInputError),
    ({"noise": "white"}, "noise", InvalidInputError),
    ({"noise": "additive"}, "rhs", InvalidInputError),
    ({"p": "mx"}, "p", InvalidTypeError),
    ({"parameter_names": ["a", "b"]}, "parameter_names", InvalidInputError),
    ({"integrator_options": 3}, "integrator_options", InvalidTypeError),
    ({"measurements": "undeclared"}, "measurements['h']", InvalidInputError),
])
def test_bad_input_names_the_argument(change, argument, error):
    x, u, w, d, p, rhs = symbols()
    kwargs = {"rhs": rhs, "dt": DT, "p": p, "measurements": {"h": x[0]}}
    kwargs.update(change)
    if kwargs["rhs"] == "short":
        kwargs["rhs"] = rhs[0]
    elif kwargs["rhs"] == "undeclared":
        kwargs["rhs"] = rhs + ca.SX.sym("k")
    if kwargs["p"] == "mx":
        kwargs["p"] = ca.MX.sym("p")
    if kwargs["measurements"] == "undeclared":
        kwargs["measurements"] = {"h": x[0] + ca.SX.sym("q")}
    method = kwargs.pop("method", "cvodes" if change.get("measurements") else "rk4")
    rhs_, dt = kwargs.pop("rhs"), kwargs.pop("dt")
    meas = kwargs.pop("measurements")
    with pytest.raises(error) as info:
        Model.from_ode(x, u, w, d, rhs_, dt, meas, method=method, **kwargs)
    assert info.value.argument == argument
