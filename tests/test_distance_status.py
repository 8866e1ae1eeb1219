"""A non-optimal solver status never becomes a number on the planner's path.

The statuses are injected by replacing ``DistanceSOCP.solve`` (monkeypatch) with
:func:`tests.solver_fakes.fake_solve`.
"""

from __future__ import annotations

import numpy as np
import pytest

import setnmpc as sn
from formulations import HalfPlane, Polygon, Segment
from formulations.distance import DistanceSOCP
from formulations.planning import reference_distance
from solvers import DiscreteMaxMinPlanner, exact_distance, exact_distance_batch
from solvers.distance import DistanceSolverError, distance_function

from .planning_cases import robot_problem
from .solver_fakes import fake_solve

CUBE = Polygon.from_inequalities(np.vstack([np.eye(3), -np.eye(3)]), np.ones(6))


def _cube_batch():
    centers = np.array([[3.0, 0.0, 0.0], [0.0, 4.0, 0.0]])
    return centers, np.stack([np.eye(3), 0.25 * np.eye(3)])


def test_planner_distance_raises_on_an_inaccurate_solve_without_fallback(monkeypatch):
    monkeypatch.setattr(DistanceSOCP, "solve", fake_solve("optimal_inaccurate"))
    centers, shapes = _cube_batch()
    with pytest.raises(sn.SolverError) as info:
        distance_function("socp")(centers, shapes, CUBE)
    err = info.value
    assert isinstance(err, DistanceSolverError)
    assert (err.status, err.method, err.batch_index) == ("inaccurate", "socp", 0)
    assert "exact_distance(Ellipsoid(" in str(err)
    with pytest.raises(DistanceSolverError):
        distance_function("auto")(centers, shapes, CUBE)


def test_the_float_distance_raises_where_full_output_reports(monkeypatch):
    monkeypatch.setattr(DistanceSOCP, "solve", fake_solve("optimal_inaccurate"))
    ell = sn.Ellipsoid.ball([3.0, 0.0, 0.0], 1.0)
    with pytest.raises(DistanceSolverError, match="inaccurate"):
        exact_distance(ell, CUBE)
    with pytest.warns(UserWarning):
        res = exact_distance(ell, CUBE, full_output=True)
    assert res.status[0] == "inaccurate"
    res = exact_distance_batch(*_cube_batch(), CUBE)
    assert list(res.status) == ["inaccurate", "inaccurate"]
    with pytest.raises(DistanceSolverError) as info:
        exact_distance_batch(*_cube_batch(), CUBE, strict=True)
    assert info.value.batch_index == 0


def test_a_failed_status_carries_the_solver_fields(monkeypatch):
    monkeypatch.setattr(DistanceSOCP, "solve", fake_solve("infeasible"))
    with pytest.raises(sn.SolverError) as info:
        distance_function("socp")(*_cube_batch(), CUBE)
    assert info.value.status == "infeasible"
    assert "CLARABEL" in info.value.solver and info.value.batch_index == 0


def test_an_inaccurate_2d_solve_falls_back_to_an_exact_method(monkeypatch):
    wall = Segment([-1.0, 0.5], [2.0, -0.5])
    rng = np.random.default_rng(3)
    centers = rng.uniform(-3, 3, (12, 2))
    roots = rng.normal(size=(12, 2, 2)) * 0.4
    shapes = roots @ np.swapaxes(roots, 1, 2)
    edges = exact_distance_batch(centers, shapes, wall, method="edges").distances
    monkeypatch.setattr(DistanceSOCP, "solve", fake_solve("optimal_inaccurate"))
    res = exact_distance_batch(centers, shapes, wall, method="socp")
    assert res.fallback.all() and "fallback" in res.method
    np.testing.assert_allclose(distance_function("socp")(centers, shapes, wall), edges,
                               rtol=0, atol=1e-12)


def test_the_planner_with_socp_never_scores_an_inaccurate_distance(monkeypatch):
    """On the half-plane wall the closed form recomputes every inaccurate item."""
    sc, problem = robot_problem(2)
    reference = DiscreteMaxMinPlanner(distance="closed_form").solve(problem, sc.initial_set)
    monkeypatch.setattr(DistanceSOCP, "solve", fake_solve("optimal_inaccurate"))
    plan = DiscreteMaxMinPlanner(distance="socp").solve(problem, sc.initial_set)
    assert plan.value == pytest.approx(reference.value, rel=1e-12)
    np.testing.assert_array_equal(plan.inputs, reference.inputs)
    monkeypatch.setattr(DistanceSOCP, "solve", fake_solve("solver_error"))
    with pytest.raises(sn.SolverError):
        DiscreteMaxMinPlanner(distance="socp").solve(problem, sc.initial_set)


def test_evaluate_refuses_an_inaccurate_reference_distance(monkeypatch):
    sc, problem = robot_problem(2)
    monkeypatch.setattr(DistanceSOCP, "solve", fake_solve("optimal_inaccurate"))
    with pytest.raises(sn.SolverError) as info:
        reference_distance(np.zeros((1, 2)), np.eye(2)[None], problem.stage_reward.wall)
    assert (info.value.status, info.value.method) == ("optimal_inaccurate", "socp")
    with pytest.raises(RuntimeError, match="optimal_inaccurate"):
        problem.evaluate(sc.initial_set, problem.inputs[[0, 0]])


def test_batch_checks_are_scale_free_and_name_the_item():
    plane = HalfPlane([0.0, 1.0], -1.0)
    tiny = 1e-9 * np.array([[1.0, 0.5], [0.49, 1.0]])  # 2 % asymmetric
    shapes = np.stack([np.eye(2), tiny])
    with pytest.raises(sn.BatchError, match="symmetric") as info:
        exact_distance_batch(np.zeros((2, 2)), shapes, plane)
    assert info.value.batch_index == 1
    negative = 1e-9 * np.diag([1.0, -0.01])
    with pytest.raises(sn.BatchError, match="positive semi-definite") as info:
        exact_distance_batch(np.zeros((2, 2)), np.stack([negative, np.eye(2)]), plane)
    assert info.value.batch_index == 0
    small = exact_distance_batch(np.zeros((1, 2)), 1e-12 * np.eye(2)[None], plane)
    assert small.distances[0] == pytest.approx(1.0 - 1e-6, rel=1e-12)
    with pytest.raises(sn.BatchError) as info:
        exact_distance_batch(np.array([[0.0, 0.0], [np.nan, 0.0]]), np.stack([np.eye(2)] * 2),
                             plane)
    assert (info.value.batch_index, info.value.argument) == (1, "centers")
