"""Bad input, the rest (issue 22): empty batches give empty results; a user's distance
callable is checked where it is called."""

import numpy as np
import pytest

from formulations import HalfPlane, Line, Polygon, Segment, Walls
from solvers.distance import approximate_distance_batch, exact_distance_batch

WALLS = {
    "halfplane": HalfPlane([0.0, 1.0], 0.0),
    "line": Line([1.0, 0.0], 0.0),
    "segment": Segment([0.0, 0.0], [1.0, 0.0]),
    "polygon": Polygon([[0, 0], [1, 0], [0, 1]]),
    "union": Walls([HalfPlane([0, 1], 0), Segment([0, 0], [1, 1])]),
    "3-d halfspace": HalfPlane([0.0, 0.0, 1.0], 0.0),
}


@pytest.mark.parametrize("name", sorted(WALLS))
@pytest.mark.parametrize("method", ["auto", "socp"])
def test_an_empty_batch_has_an_empty_exact_result(name, method):
    wall = WALLS[name]
    k = wall.dim
    res = exact_distance_batch(np.zeros((0, k)), np.zeros((0, k, k)), wall, method=method,
                               strict=True)
    assert len(res) == 0 and res.distances.shape == (0,)
    assert res.ellipsoid_points.shape == res.wall_points.shape == (0, k)
    assert res.status.shape == res.fallback.shape == (0,)


@pytest.mark.parametrize("name", sorted(WALLS))
@pytest.mark.parametrize("method", ["center", "ball", "sampled"])
def test_an_empty_batch_has_an_empty_approximate_result(name, method):
    wall = WALLS[name]
    k = wall.dim
    res = approximate_distance_batch(np.zeros((0, k)), np.zeros((0, k, k)), wall, method)
    assert res.distances.shape == (0,) and res.wall_points.shape == (0, k)


def test_an_empty_batch_still_checks_its_shapes():
    with pytest.raises(ValueError, match=r"shapes must have shape \(0, 2, 2\)"):
        exact_distance_batch(np.zeros((0, 2)), np.zeros((1, 2, 2)), WALLS["halfplane"])


def _planner_problem():
    from formulations.scenarios import paper_scenario

    sc = paper_scenario()
    return sc, sc.problem(use="set", kappa=2.0)


@pytest.mark.parametrize("bad, error", [
    (lambda c, x, w: 0.1, "must return shape"),                          # 0-D
    (lambda c, x, w: np.zeros(len(c) + 1), "must return shape"),         # wrong length
    (lambda c, x, w: ["a"] * len(c), "array of real numbers"),
    (lambda c, x, w: np.full(len(c), 1j), "complex"),
    (lambda c, x, w: [[0.1], [0.1, 0.2]], "array of real numbers"),   # ragged
])
def test_a_bad_user_distance_is_refused_where_it_is_called(bad, error):
    from setnmpc.errors import SetnmpcError
    from solvers.distance import distance_function
    from solvers.planning import DiscreteMaxMinPlanner

    fn = distance_function(bad)
    with pytest.raises(SetnmpcError, match=error) as info:
        fn(np.zeros((2, 2)), np.zeros((2, 2, 2)), WALLS["halfplane"])
    assert info.value.argument == "distance"
    sc, problem = _planner_problem()
    with pytest.raises(SetnmpcError, match=error):
        DiscreteMaxMinPlanner(distance=bad).solve(problem, sc.initial_set)


def test_a_good_user_distance_is_passed_through():
    from solvers.distance import distance_function

    fn = distance_function(lambda c, x, w: [0.5] * len(c))
    out = fn(np.zeros((3, 2)), np.zeros((3, 2, 2)), WALLS["halfplane"])
    assert out.dtype == float and out.tolist() == [0.5, 0.5, 0.5]


def test_a_minus_infinite_user_distance_stops_the_planner():
    from setnmpc.errors import PlanningError
    from solvers.planning import DiscreteMaxMinPlanner

    sc, problem = _planner_problem()
    with pytest.raises(PlanningError, match="not finite"):
        DiscreteMaxMinPlanner(distance=lambda c, x, w: np.full(len(c), -np.inf)).solve(
            problem, sc.initial_set)
