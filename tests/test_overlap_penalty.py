"""The graded penalty keeps grading once a measured set overlaps the wall.

Before, ``d̃ = C + (s − d)`` stopped at ``d = 0``: every candidate whose set
overlapped the wall scored the same, and on ``long`` seed 35 the planner turned
towards the wall with its truth 9 mm from it. The depth ``δ`` of
:func:`formulations.rewards.wall_depths` is checked here against dense sampling
of the ellipse boundary and the symbolic reward against the numpy one on overlapping
sets; the closed loop on that seed is in ``tests/test_filter_long.py``.
"""

import numpy as np
import pytest

from formulations import HalfPlane, Line, Segment, Walls
from formulations.rewards import WallFollowingReward, wall_depths
from solvers.distance import distance_function
from solvers.planning._level_kernel import level_kernel
from tests.planning_cases import robot_problem


def _boundary(center, shape, count=20000):
    """Dense points on the boundary of E(c, X) in 2-D."""
    t = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    val, vec = np.linalg.eigh(shape)
    root = vec * np.sqrt(np.maximum(val, 0.0))
    return center + (root @ np.stack([np.cos(t), np.sin(t)])).T


def _sampled_depth(center, shape, wall):
    """How far E must move to clear the wall, from the boundary samples alone."""
    pts = _boundary(center, shape)
    if isinstance(wall, Walls):
        return max(_sampled_depth(center, shape, m) for m in wall.members)
    s = pts @ wall.normal - wall.offset
    if isinstance(wall, HalfPlane):
        return max(0.0, -s.min())          # push along +n until every point is outside
    # a line: push to whichever side is nearer
    return max(0.0, min(s.max(), -s.min()))


WALLS = [HalfPlane([0.0, 1.0], 0.0), HalfPlane([0.6, -0.8], -0.1), Line([1.0, 1.0], 0.05),
         Walls([HalfPlane([0.0, 1.0], 0.0), HalfPlane([0.0, -1.0], -0.4)])]


@pytest.mark.parametrize("wall", WALLS)
def test_depth_matches_dense_sampling(wall):
    rng = np.random.default_rng(11)
    centers = rng.uniform(-0.1, 0.2, size=(40, 2))
    f = rng.standard_normal((40, 2, 2)) * 0.05
    shapes = f @ np.swapaxes(f, 1, 2)
    shapes[0] = np.diag([0.01, 0.0])                      # a flat ellipse
    got = wall_depths(centers, shapes, wall)
    want = np.array([_sampled_depth(c, x, wall) for c, x in zip(centers, shapes, strict=True)])
    assert (want > 0).sum() >= 10 and (want == 0).sum() >= 1   # both cases are exercised
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_walls_without_a_closed_form_count_zero():
    seg = Segment([0.0, 0.0], [1.0, 0.0])
    assert wall_depths(np.array([[0.5, 0.0]]), np.eye(2)[None] * 0.01, seg)[0] == 0.0


def _overlapping_level():
    rng = np.random.default_rng(5)
    c = np.column_stack([rng.uniform(0, 2, 12), rng.uniform(-0.02, 0.06, 12),
                         np.deg2rad(rng.uniform(-10, 10, 12))])
    x = np.array([np.diag([1e-4, (0.01 + 0.004 * i) ** 2, 1e-3]) for i in range(12)])
    cov = np.array([np.diag([1e-4, 4e-4, 1e-3])] * 12)
    return c, x, cov


@pytest.mark.parametrize("reward", [{}, {"kappa": 2.0}, {"use": "mean", "kappa": 3.0},
                                    {"wall": Line([0.0, 1.0], 0.0)}])
def test_symbolic_reward_equals_numpy_on_overlapping_sets(reward):
    _, problem = robot_problem(2, **reward)
    c, x, cov = _overlapping_level()
    want = problem.stage_reward.state_values(c, x, cov, distance_function("auto"))
    pos = problem.stage_reward.measured_ellipsoids(c, x, cov)
    assert (wall_depths(*pos, problem.stage_reward.wall) > 0).sum() >= 3
    kernel = level_kernel(problem, compile=False)
    np.testing.assert_allclose(kernel.reward(c, x, cov), want, rtol=1e-9, atol=1e-12)


def test_deeper_overlap_scores_worse_only_when_graded():
    wall = HalfPlane([0.0, 1.0], 0.0)
    c = np.array([[1.0, 0.01, 0.0], [1.0, -0.01, 0.0]])      # the second one deeper
    x = np.array([np.diag([1e-4, 0.03**2, 1e-4])] * 2)
    cov = np.zeros((2, 3, 3))
    dist = distance_function("auto")
    graded = WallFollowingReward(wall=wall, safety_distance=0.05)
    flat = WallFollowingReward(wall=wall, safety_distance=0.05, penalty="flat")
    r = graded.state_values(c, x, cov, dist)
    assert r[1] < r[0]
    # d̃ = C + s + δ with δ = 0.03 − c_y
    np.testing.assert_allclose(r, -(1.0 + 0.05 + 0.03 - c[:, 1]) ** 2)
    r_flat = flat.state_values(c, x, cov, dist)
    assert r_flat[0] == r_flat[1]
    lo, hi = graded.state_bounds(c, x, cov, distance_function("ball"),
                                 distance_function("sampled"))
    assert np.all(lo <= r + 1e-12) and np.all(r <= hi + 1e-12)


def test_the_socp_distance_grades_overlaps_as_the_closed_form_does():
    """The SOCP's distance of an overlapping set is 0 only up to its tolerance; the
    penalty's depth must not depend on that."""
    _, problem = robot_problem(2, kappa=2.0)
    c, x, cov = _overlapping_level()
    reward = problem.stage_reward
    exact = reward.state_values(c, x, cov, distance_function("auto"))
    socp = reward.state_values(c, x, cov, distance_function("socp"))
    np.testing.assert_allclose(socp, exact, rtol=1e-7)
    assert len(set(np.round(exact, 9))) == len(exact)        # every overlap scored apart
