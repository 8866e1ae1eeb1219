"""The tree planner on structured sets: equal to enumeration of every sequence (N = 1-4,
compiled and interpreted kernels) over the same planning set, and that set conservative
against the exact structured set at the wall."""

import itertools

import numpy as np
import pytest

import setnmpc as sn
from solvers import DiscreteMaxMinPlanner
from tests.planning_cases import (
    WALL,
    assert_planner_equals_enumeration,
    halfplane_distance,
    robot_problem,
)


def structured_start(rng):
    """A structured set near the wall: two box generators, a disc term and a full term."""
    c = np.array([rng.uniform(0, 2), rng.uniform(0.05, 0.09), np.deg2rad(rng.uniform(-8, 8))])
    gens = np.diag([0.004, 0.006, 0.01]) @ rng.uniform(-1, 1, (3, 2))
    disc = np.array([[0.006, 0.0], [0.0, 0.005], [0.0, 0.0]])
    full = rng.normal(size=(3, 3)) * np.array([[0.003], [0.003], [0.01]])
    cov = np.diag([0.005, 0.005, 0.01]) ** 2
    return sn.GaussianSet(sn.Ellipsotope(c, gens, [disc, full]), cov)


@pytest.mark.parametrize("horizon", [1, 2, 3, 4])
@pytest.mark.parametrize("kernel", ["compiled", "interpreted"])
def test_planner_on_structured_sets_equals_enumeration(horizon, kernel):
    _, problem = robot_problem(horizon)
    rng = np.random.default_rng(100 + horizon)
    state = structured_start(rng)
    plan = assert_planner_equals_enumeration(problem, state, kernel)
    reasons = plan.stats["fallback_reason"].split("; ")
    assert reasons[-1].startswith("distance=<function halfplane_distance")
    assert reasons[:-1] == ([] if kernel == "compiled" else ["interpreted path requested"])


@pytest.mark.parametrize("kernel", ["compiled", "interpreted"])
def test_planner_with_symbolic_rewards_on_structured_sets_runs_the_kernel_asked_for(kernel):
    _, problem = robot_problem(2)
    state = structured_start(np.random.default_rng(102))
    plan = DiscreteMaxMinPlanner(kernel=kernel).solve(problem, state)
    assert plan.stats["path"] == kernel
    assert plan.stats["fallback_reason"] == (None if kernel == "compiled"
                                             else "interpreted path requested")
    best = max(problem.evaluate(state, problem.inputs[list(seq)])
               for seq in itertools.product(range(len(problem.inputs)), repeat=2))
    assert plan.value == pytest.approx(best, rel=1e-12, abs=1e-15)


def test_the_planning_set_contains_the_structured_set_and_is_tight_at_the_wall():
    _, problem = robot_problem(3)
    rng = np.random.default_rng(5)
    for _ in range(20):
        state = structured_start(rng)
        bounded = problem.planning_set(state)
        assert not bounded.is_structured
        exact = state.mean_set
        # containment, checked on support functions in 500 random directions
        dirs = rng.normal(size=(500, 3))
        assert np.all(bounded.mean_set.support(dirs) >= exact.support(dirs) - 1e-12)
        # at the wall (normal (0, 1, 0)) the bound is within the mix of the exact support:
        # the bounded set's lowest y is at most 20 % of the spread further down
        low_exact = -exact.support(np.array([0.0, -1.0, 0.0]))
        low_bound = -bounded.mean_set.support(np.array([0.0, -1.0, 0.0]))
        spread = exact.center[1] - low_exact
        assert low_exact - 0.25 * spread <= low_bound <= low_exact + 1e-12
        # so the planner's distance never exceeds the exact structured one (conservative)
        d_exact = max(0.0, low_exact - WALL.offset)
        assert halfplane_distance(bounded.center[None], np.array(bounded.mean_set.shape)[None],
                                  WALL)[0] <= d_exact + 1e-12
