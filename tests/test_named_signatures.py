"""Every CasADi function of ``solvers/planning`` names its inputs and outputs.

CasADi's defaults are ``i0, i1, …`` and ``o0, o1, …``; a function that keeps them
can only be called by position. The named kernels are also checked to give the same
numbers when their rows are handed over in another order (they are looked up by
name, not position).
"""

import re

import casadi as ca
import numpy as np
import pytest

from formulations.planning import ScheduledMeasurement
from formulations.scenarios import paper_scenario
from setnmpc.errors import InvalidInputError
from solvers.planning._continuous_nlp import expanded_dynamics
from solvers.planning._level_kernel import _node, predict_function, update_function
from solvers.planning._named_kernel import NamedKernel, named

DEFAULT = re.compile(r"^[io]\d+$")


def _problem():
    sc = paper_scenario()
    name = sc.model.measurement_names[0]
    k = sc.model.measurement_dim(name)
    return sc.problem(horizon=3, measurements=(
        ScheduledMeasurement(2, name, 1e-4 * np.eye(k)),))


def _assert_named(fun: ca.Function):
    names = [*fun.name_in(), *fun.name_out()]
    assert not [n for n in names if DEFAULT.match(n)], (fun.name(), names)
    assert len(set(fun.name_in())) == fun.n_in() and len(set(fun.name_out())) == fun.n_out()


def test_kernel_functions_are_named():
    problem = _problem()
    children, reason = predict_function(problem)
    assert reason is None
    _assert_named(children)
    assert children.name_out() == ["c_next", "X_next", "C_next", "stage_reward",
                                   "terminal_reward"]
    _assert_named(_node(problem)[0])
    _assert_named(update_function(problem, 0))
    dynamics, _ = expanded_dynamics(problem.model)
    _assert_named(dynamics)
    assert dynamics.name_in() == ["x", "u", "w", "d"] and dynamics.name_out() == ["x_next"]


def test_named_kernel_is_called_by_name():
    a, b = ca.SX.sym("a", 2), ca.SX.sym("b", 1)
    fun = named("f", {"a": a, "b": b}, {"diff": a - b, "sum": ca.sum1(a) + b})
    kernel = NamedKernel(fun)
    rows_a, rows_b = np.arange(6.0).reshape(3, 2), np.array([[1.0], [2.0], [3.0]])
    out = kernel({"b": rows_b, "a": rows_a})  # any order: looked up by name
    np.testing.assert_allclose(out["diff"], rows_a - rows_b)
    np.testing.assert_allclose(out["sum"][:, 0], rows_a.sum(axis=1) + rows_b[:, 0])
    with pytest.raises(InvalidInputError) as err:
        NamedKernel(fun, shared=("a",))  # shared inputs must be the trailing ones
    assert err.value.argument == "shared"
