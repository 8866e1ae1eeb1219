"""``Plan.stats`` and ``Plan.status`` say what the planners did and proved.

The node counts are checked against the tree that brute-force enumeration walks:
every prefix of every sequence in ``Uᴺ``, ``Σ_{d=1}^{N} K^d`` nodes.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import setnmpc as sn
from solvers import ContinuousPlanner, DiscreteMaxMinPlanner
from solvers.planning import MultiStagePlanner
from tests.planning_cases import halfplane_distance, random_start, robot_problem

# Close to the wall and heading into it: branch and bound prunes whole subtrees.
TOWARDS_WALL = sn.GaussianSet(sn.Ellipsoid([0.0, 0.07, np.deg2rad(-10)],
                                           np.diag([1e-4, 1e-4, 0])),
                              np.diag([1e-4, 1e-4, 1e-4]))


def enumerated_tree_size(k, horizon):
    """Nodes of the search tree: the distinct non-empty prefixes of all sequences."""
    return len({seq[:d] for seq in itertools.product(range(k), repeat=horizon)
                for d in range(1, horizon + 1)})


def check_counts(plan, k, horizon, prune):
    stats = plan.stats
    assert stats["tree_size"] == enumerated_tree_size(k, horizon)
    assert stats["nodes_evaluated"] <= stats["tree_size"]
    assert stats["nodes_evaluated"] + stats["nodes_skipped"] == stats["tree_size"]
    assert stats["nodes_pruned"] <= stats["nodes_evaluated"]
    if not prune:
        assert stats["nodes_pruned"] == stats["nodes_skipped"] == 0
        assert stats["incumbent_evaluations"] == 0
        assert stats["nodes_evaluated"] == stats["tree_size"]


@pytest.mark.parametrize("horizon", [1, 2, 3])
@pytest.mark.parametrize("prune", [True, False])
@pytest.mark.parametrize("kernel", ["batched", "interpreted"])
def test_node_counts_add_up_to_the_tree(horizon, prune, kernel):
    _, problem = robot_problem(horizon)
    k = len(problem.inputs)
    for state in (TOWARDS_WALL, random_start(np.random.default_rng(horizon))):
        plan = DiscreteMaxMinPlanner(prune=prune, kernel=kernel).solve(problem, state)
        check_counts(plan, k, horizon, prune)
        assert plan.status == "optimal"


def test_incumbent_dives_are_counted_apart():
    _, problem = robot_problem(4)
    k = len(problem.inputs)
    full = DiscreteMaxMinPlanner(prune=False, kernel="batched").solve(problem, TOWARDS_WALL)
    # The batched path dives for a first incumbent: greedily (beam width 1: K
    # children at each depth), by a beam of W nodes (K children of each of the
    # min(W, K^(d−1)) kept at depth d − 1), or along a given warm start (one node
    # at each depth).
    beam = sum(k * min(25, k ** (d - 1)) for d in range(1, 5))
    for warm_start, width, dive in ((None, 1, 4 * k), (None, 25, beam),
                                    ([0, 0, 0, 0], 25, 4)):
        plan = DiscreteMaxMinPlanner(kernel="batched", beam_width=width).solve(
            problem, TOWARDS_WALL, warm_start=warm_start)
        check_counts(plan, k, 4, prune=True)
        assert plan.stats["nodes_pruned"] > 0
        assert plan.stats["incumbent_evaluations"] == dive
        if warm_start is None:  # the greedy incumbent prunes whole subtrees here
            assert plan.stats["nodes_skipped"] > 0
        assert plan.value == pytest.approx(full.value, rel=1e-12)


def test_bounds_decide_nodes_and_the_counts_still_add_up():
    _, problem = robot_problem(4)
    plan = DiscreteMaxMinPlanner(distance_bounds=True, kernel="batched").solve(problem,
                                                                               TOWARDS_WALL)
    check_counts(plan, len(problem.inputs), 4, prune=True)
    assert plan.stats["approximate_evaluations"] > 0 and plan.stats["exact_solves"] > 0
    assert plan.status == "optimal"


@pytest.mark.parametrize("method", ["center", "ball", halfplane_distance])
@pytest.mark.parametrize("prune", [True, False])
def test_approximate_distances_are_not_exact_solves(method, prune):
    _, problem = robot_problem(3)
    plan = DiscreteMaxMinPlanner(distance=method, prune=prune, kernel="batched").solve(
        problem, TOWARDS_WALL)
    assert plan.status == "approximate-distance"
    assert plan.stats["exact_solves"] == 0
    assert plan.stats["approximate_evaluations"] > 0
    check_counts(plan, len(problem.inputs), 3, prune)


def test_exact_distances_are_exact_solves():
    _, problem = robot_problem(2)
    plan = DiscreteMaxMinPlanner(distance="closed_form", kernel="batched").solve(problem,
                                                                                 TOWARDS_WALL)
    assert plan.status == "optimal"
    assert plan.stats["exact_solves"] > 0
    assert plan.stats["approximate_evaluations"] == 0


@pytest.mark.parametrize(("method", "status"), [("auto", "optimal"),
                                                ("center", "approximate-distance")])
def test_multistage_status_and_distance_counts(method, status):
    _, problem = robot_problem(2)
    plan = MultiStagePlanner(distance=method).solve(problem, TOWARDS_WALL)
    assert plan.status == status
    if status == "optimal":
        assert plan.stats["exact_solves"] > 0 and plan.stats["approximate_evaluations"] == 0
    else:
        assert plan.stats["exact_solves"] == 0 and plan.stats["approximate_evaluations"] > 0


def test_continuous_planner_counts_approximate_distances_apart():
    _, problem = robot_problem(2)
    exact = ContinuousPlanner().solve(problem, TOWARDS_WALL)
    approx = ContinuousPlanner(distance="center").solve(problem, TOWARDS_WALL)
    assert exact.stats["exact_solves"] > 0 and exact.stats["approximate_evaluations"] == 0
    assert approx.stats["exact_solves"] == 0 and approx.stats["approximate_evaluations"] > 0
    for plan in (exact, approx):
        assert plan.stats["nodes_evaluated"] <= sum(len(problem.inputs)**d for d in (1, 2))
