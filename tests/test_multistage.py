"""The multi-stage planner against brute-force recursion over the scenario tree.

The reference re-derives the tree value from single-set predictions
(:meth:`PlanningProblem.predict_step` on one set at a time, the batched numpy
path) and the SOCP reference distance — neither the level kernel nor the closed
form the planner scores with.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from formulations.planning import reference_distance
from formulations.scenarios import PRESETS
from setnmpc import Ellipsoid, GaussianSet
from solvers.planning import MultiStagePlanner, branch_values


def _problem(inputs_deg=(-4.0, 0.0, 4.0), horizon=3, kappa=1.0, **kw):
    par = dict(PRESETS["paper"].parameters, inputs_deg=inputs_deg, horizon=horizon, **kw)
    scenario = PRESETS["paper"].factory(**par)
    return scenario, scenario.problem(use="mean", kappa=kappa)


def _start(y=0.07, heading=-0.05):
    return GaussianSet(Ellipsoid.point([0.5, y, heading]),
                       np.diag([1e-4, 2e-4, 3e-4]))


def _brute(problem, values, robust, aggregate, state, depth=0, branch=None):
    """``V(S)`` by recursion: r(S) + max_u [q(u) + A_b V(S⁺(u, b))], one set at a time."""
    c, x, cov = state
    n = problem.horizon
    reward = problem.terminal if depth == n else problem.stage_reward
    own = float(reward.state_values(c[None], x[None], cov[None], reference_distance)[0])
    if depth == n:
        return own
    q = problem.stage_reward.input_values(problem.inputs)
    best = -np.inf
    for j, u in enumerate(problem.inputs):
        branches = range(len(values)) if depth < robust else [branch]
        vals = []
        for b in branches:
            prob = replace(problem, bias_set=Ellipsoid.point(values[b]))
            nc, nx, ncov = prob.predict_step(c[None], x[None], cov[None], u[None], depth + 1)
            vals.append(_brute(problem, values, robust, aggregate, (nc[0], nx[0], ncov[0]),
                               depth + 1, b))
        agg = np.mean(vals) if aggregate == "mean" else np.min(vals)
        best = max(best, q[j] + agg)
    return own + best


@pytest.mark.parametrize("robust, aggregate", [(1, "mean"), (1, "worst"), (2, "mean"),
                                               (3, "worst")])
def test_tree_value_matches_brute_force(robust, aggregate):
    scenario, problem = _problem()
    values = branch_values(scenario.bias_set)
    state = _start()
    plan = MultiStagePlanner(values, robust_horizon=robust, aggregate=aggregate).solve(
        problem, state)
    ref = _brute(problem, values, robust, aggregate,
                 (state.center, state.mean_set.shape, state.cov))
    assert plan.value == pytest.approx(ref, rel=1e-7, abs=1e-10)
    # the first input is a maximiser of the per-input values the planner reports
    first = np.asarray(plan.stats["first_input_values"])
    assert plan.indices[0] == int(np.argmax(first))


def test_node_count_and_nominal_path():
    scenario, problem = _problem(horizon=3)
    plan = MultiStagePlanner(branch_values(scenario.bias_set), robust_horizon=1).solve(
        problem, _start())
    k, b = 3, 3
    assert plan.stats["nodes_evaluated"] == k * b + k * b * k + k * b * k * k
    # the predicted sets follow the nominal branch (bias 0) along the plan's inputs
    nominal = replace(problem, bias_set=Ellipsoid.point([0.0]))
    ref = nominal.predict_sequence(_start(), plan.inputs)
    for got, want in zip(plan.predicted, ref, strict=True):
        np.testing.assert_allclose(got.center, want.center, atol=1e-12)
        np.testing.assert_allclose(got.cov, want.cov, atol=1e-14)


def test_worst_case_never_scores_above_the_mean():
    scenario, problem = _problem()
    values = branch_values(scenario.bias_set)
    for y in (0.04, 0.06, 0.09):
        mean = MultiStagePlanner(values, aggregate="mean").solve(problem, _start(y)).value
        worst = MultiStagePlanner(values, aggregate="worst").solve(problem, _start(y)).value
        assert worst <= mean + 1e-12


def test_batched_path_agrees_with_the_kernel():
    """inflate=True has no kernel: the batched numpy path must give the same tree."""
    scenario, problem = _problem(kappa=2.0)
    values = branch_values(scenario.bias_set)
    kernel = MultiStagePlanner(values).solve(problem, _start())
    # the EKF point estimate has no linearization error to inflate with: same sets
    batched = MultiStagePlanner(values).solve(replace(problem, inflate=True), _start())
    assert kernel.stats["path"] in ("compiled", "interpreted")
    assert batched.stats["path"].startswith("batched")
    assert batched.value == pytest.approx(kernel.value, rel=1e-9)
    np.testing.assert_array_equal(batched.indices, kernel.indices)


def test_branch_values_are_the_centre_and_the_axis_ends():
    np.testing.assert_allclose(branch_values(Ellipsoid([0.0], [[4.0]])), [[0.0], [-2.0], [2.0]])
    shape = np.array([[4.0, 1.0], [1.0, 2.0]])
    e = Ellipsoid([1.0, -1.0], shape)
    pts = branch_values(e)
    assert pts.shape == (5, 2)
    np.testing.assert_allclose(pts[0], [1.0, -1.0])
    d = pts[1:] - e.center
    np.testing.assert_allclose(np.einsum("bi,ij,bj->b", d, np.linalg.inv(shape), d), 1.0)
    assert len(branch_values(Ellipsoid.point([0.3]))) == 1


def test_bad_arguments_are_refused():
    _, problem = _problem()
    with pytest.raises(ValueError, match="robust_horizon"):
        MultiStagePlanner(robust_horizon=0)
    with pytest.raises(ValueError, match="robust_horizon"):
        MultiStagePlanner(robust_horizon=1.5)
    with pytest.raises(ValueError, match="aggregate"):
        MultiStagePlanner(aggregate="max")
    with pytest.raises(ValueError, match="branches"):
        MultiStagePlanner(branches=[[np.nan]])
    with pytest.raises(ValueError, match="components"):
        MultiStagePlanner(branches=[[0.0, 1.0]]).solve(problem, _start())
    with pytest.raises(TypeError, match="state_set"):
        MultiStagePlanner().solve(problem, "not a set")
    continuous = replace(problem, inputs=None)
    with pytest.raises(ValueError, match="discrete input set"):
        MultiStagePlanner().solve(continuous, _start())
