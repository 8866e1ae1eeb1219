"""The typed error family of setnmpc.errors: hierarchy, structured fields, pickling."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import setnmpc as sn
from setnmpc import errors


def test_every_error_is_a_setnmpc_error_and_a_builtin_one():
    assert issubclass(sn.InvalidInputError, ValueError)
    assert issubclass(sn.DimensionError, sn.InvalidInputError)
    assert issubclass(sn.InvalidTypeError, TypeError)
    assert issubclass(sn.InvalidTypeError, sn.InvalidInputError)
    assert issubclass(sn.BatchError, ValueError)
    assert issubclass(sn.SolverError, RuntimeError)
    assert issubclass(sn.PlanningError, RuntimeError)
    for name in errors.__all__:
        assert issubclass(getattr(errors, name), sn.SetnmpcError)
        assert getattr(sn, name) is getattr(errors, name)


@pytest.mark.parametrize("err", [
    sn.InvalidInputError("x contains NaN or inf", argument="x"),
    sn.InvalidTypeError("m must be an integer >= 1, got 1.5", argument="m"),
    sn.BatchError("shapes at batch index 3 is not finite", batch_index=3, argument="shapes"),
    sn.SolverError("inaccurate", status="optimal_inaccurate", method="socp", batch_index=2),
    sn.PlanningError("prediction failed", (0.5, -1.0)),
])
def test_errors_pickle_with_their_fields(err):
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is type(err) and str(back) == str(err)
    assert back.__dict__ == err.__dict__


def test_validation_errors_name_the_argument():
    with pytest.raises(sn.DimensionError) as info:
        sn.Ellipsoid([0.0, 0.0], np.eye(3))
    assert info.value.argument == "shape"
    with pytest.raises(sn.InvalidInputError) as info:
        sn.Ellipsoid([0.0, np.nan], np.eye(2))
    assert info.value.argument == "center"
    with pytest.raises(sn.InvalidTypeError) as info:
        sn.Ellipsoid("ab", np.eye(2))
    assert info.value.argument == "center"


def test_a_bad_batch_item_is_carried_as_a_field():
    from setnmpc.linearization import check_finite_batch, check_psd_batch

    mats = np.stack([np.eye(2), np.eye(2), -np.eye(2)])
    with pytest.raises(sn.BatchError, match="batch index 2") as info:
        check_psd_batch(mats, "shapes")
    assert (info.value.batch_index, info.value.argument) == (2, "shapes")
    arr = np.zeros((4, 2))
    arr[1, 0] = np.inf
    with pytest.raises(sn.BatchError) as info:
        check_finite_batch(arr, "centers")
    assert info.value.batch_index == 1


def test_the_planner_reads_the_batch_index_not_the_message():
    """The failing item's input prefix comes from ``BatchError.batch_index``."""
    import casadi as ca

    from formulations import PlanningProblem, WorstMemberReward
    from solvers import DiscreteMaxMinPlanner

    x, u, w, d = (ca.SX.sym(n) for n in "xuwd")
    model = sn.Model(x, u, w, d, x + ca.sqrt(u) + w + d)
    reward = WorstMemberReward(member_reward=lambda means, cov: -means[:, 0] ** 2, state_sup=0.0)
    problem = PlanningProblem(model=model, noise_cov=[[1e-4]],
                              bias_set=sn.Ellipsoid([0.0], [[1e-4]]), horizon=1,
                              stage_reward=reward, inputs=[0.25, 1.0, -1.0])
    state = sn.GaussianSet(sn.Ellipsoid([-1.0], [[1e-2]]), [[1e-3]])
    with pytest.raises(sn.PlanningError) as info:
        DiscreteMaxMinPlanner(distance="center", prune=False, kernel="batched").solve(
            problem, state)
    assert info.value.prefix == (-1.0,)
    assert isinstance(info.value.__cause__, sn.BatchError)
    assert info.value.__cause__.batch_index == 2
