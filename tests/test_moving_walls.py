"""Moving walls, and the planners on the navigation rewards: each predicted set is
measured against the walls at the plant's time, and every planner equals enumeration.

The enumeration is checked twice: through ``PlanningProblem.evaluate`` (which shares
the prediction with the planner) and, for N ≤ 3, through an independent numpy
restatement (``tests/oracle_planner.py``'s prediction, boundary sampling for the
goal and the clearance, the moving polygon translated here by hand).
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

import setnmpc as sn
from formulations import (
    ClearanceReward,
    GoalReward,
    HalfPlane,
    Line,
    MovingWall,
    PlanningProblem,
    Polygon,
    Segment,
    WallFollowingReward,
    Walls,
    translated,
    wall_at,
)
from formulations.scenarios import paper_scenario
from setnmpc.errors import DimensionError, InvalidInputError
from solvers import exact_distance
from solvers.distance import distance_function
from solvers.planning import ContinuousPlanner, DiscreteMaxMinPlanner, MultiStagePlanner
from tests import oracle_planner as oracle

AUTO = distance_function("auto")
VELOCITY = np.array([-0.004, 0.003])
TRIANGLE = Polygon([[0.08, 0.05], [0.12, 0.05], [0.10, 0.09]])
BOX = Polygon([[0.02, 0.16], [0.06, 0.16], [0.06, 0.2], [0.02, 0.2]])
FLOOR = HalfPlane([0.0, 1.0], 0.0)               # y <= 0
GOAL = (0.3, 0.16)
SAFETY = 0.03


@pytest.fixture(scope="module")
def kernel_cache_dir(tmp_path_factory):
    """A private kernel cache: the compiled kernels are built once for this module."""
    path = tmp_path_factory.mktemp("kernels")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SETNMPC_CACHE_DIR", str(path))
        yield path


# -- the wall itself -----------------------------------------------------------------
@pytest.mark.parametrize("wall", [HalfPlane([1.0, 2.0], 0.3), Line([0.0, 1.0], -0.2),
                                  Segment([0.0, 0.0], [0.3, 0.1]), BOX,
                                  Walls([FLOOR, TRIANGLE])])
def test_a_moving_wall_at_a_time_is_the_translated_wall(wall):
    moving = MovingWall(wall, [0.05, -0.02])
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.5, 0.5, size=(200, 2))
    assert moving.at(0) is wall
    for step in (1, 4, 10):
        fixed = moving.at(step)
        assert moving.at(step) is fixed                       # cached per time
        offset = step * np.array([0.05, -0.02])
        np.testing.assert_allclose(fixed.distance_to(pts), wall.distance_to(pts - offset),
                                   rtol=1e-12, atol=1e-12)
        ellipse = sn.Ellipsoid([0.1, 0.4], [[0.01, 0.002], [0.002, 0.004]])
        shifted = sn.Ellipsoid(ellipse.center - offset, ellipse.shape)
        for member, base in zip(fixed.members, wall.members, strict=True):
            assert exact_distance(ellipse, member) == pytest.approx(
                exact_distance(shifted, base), rel=1e-7, abs=1e-9)


def test_a_union_of_fixed_and_moving_walls_moves_only_the_moving_ones():
    moving = MovingWall(TRIANGLE, VELOCITY)
    union = Walls([FLOOR, moving, BOX])
    at = wall_at(union, 3)
    assert at.members[0] is FLOOR and at.members[2] is BOX
    np.testing.assert_allclose(at.members[1].vertices, TRIANGLE.vertices + 3 * VELOCITY)
    assert wall_at(union, 3) is at
    assert wall_at(Walls([FLOOR, BOX]), 3).members == (FLOOR, BOX)
    shift = np.array([1.0, 0.0])
    np.testing.assert_allclose(translated(BOX, shift).vertices, BOX.vertices + shift)


@pytest.mark.parametrize("velocity", [[np.nan, 0.0], [0.0, np.inf], [1.0, 2.0, 3.0], [1.0]])
def test_a_bad_velocity_is_refused_by_name(velocity):
    with pytest.raises(InvalidInputError) as err:
        MovingWall(BOX, velocity)
    assert err.value.argument == "velocity"
    if len(velocity) != 2:
        assert isinstance(err.value, DimensionError)


# -- the problems ----------------------------------------------------------------------
def _problem(reward, horizon, time=0, terminal=None):
    sc = paper_scenario()
    return PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                           horizon=horizon, stage_reward=reward, terminal_reward=terminal,
                           inputs=sc.inputs, time=time,
                           input_bounds=(np.array([-np.deg2rad(4)]), np.array([np.deg2rad(4)])))


def _start(seed):
    rng = np.random.default_rng(seed)
    c = np.array([rng.uniform(0.0, 0.04), rng.uniform(0.09, 0.12), rng.uniform(-0.2, 0.3)])
    f = rng.standard_normal((3, 3)) * np.array([0.006, 0.006, 0.01])
    return sn.GaussianSet(sn.Ellipsoid(c, f @ f.T + 1e-6 * np.eye(3)), np.eye(3) * 1e-5)


MOVING_TRIANGLE = MovingWall(TRIANGLE, VELOCITY)
MOVING_FLOOR = MovingWall(FLOOR, [0.0, 0.012])
REWARDS = {
    # symbolic forms with closed forms only: cheap to compile
    "goal": GoalReward(GOAL, weight=10.0),
    "clearance": ClearanceReward([FLOOR, Line([1.0, 1.0], 0.2)], SAFETY, kappa=1.0),
    "sum-moving-floor": GoalReward(GOAL, weight=10.0) + ClearanceReward(
        [MOVING_FLOOR, HalfPlane([1.0, 0.0], -0.02)], SAFETY),
    # polygons (the edge method: a large kernel) and a moving polygon
    "sum-moving-polygon": GoalReward(GOAL, weight=10.0) + 2.0 * ClearanceReward(
        [BOX, MOVING_TRIANGLE, FLOOR], SAFETY),
}
COMPILED = ("goal", "clearance", "sum-moving-floor")


def _enumerate(problem, state):
    k = len(problem.inputs)
    values = {seq: problem.evaluate(state, problem.inputs[list(seq)], distance=AUTO)
              for seq in itertools.product(range(k), repeat=problem.horizon)}
    best = max(values, key=values.get)
    return values[best], values


@pytest.mark.parametrize("name", sorted(REWARDS))
@pytest.mark.parametrize("horizon", [1, 2, 3, 4])
def test_the_planner_equals_enumeration(name, horizon, kernel_cache_dir):
    time = 0 if name in ("goal", "clearance") else 2
    problem = _problem(REWARDS[name], horizon, time=time)
    kernels = ["interpreted", "batched"] + (["compiled"] if name in COMPILED else [])
    for seed in (1, 2) if horizon < 4 else (1,):
        state = _start(seed)
        best, values = _enumerate(problem, state)
        for kernel in kernels:
            plan = DiscreteMaxMinPlanner(kernel=kernel).solve(problem, state)
            assert plan.stats["path"] == kernel
            assert plan.value == pytest.approx(best, rel=1e-9, abs=1e-12)
            assert plan.value == pytest.approx(problem.evaluate(state, plan.inputs,
                                                                distance=AUTO), rel=1e-9)
            assert values[tuple(plan.indices)] == pytest.approx(best, rel=1e-9, abs=1e-12)


def test_time_moves_the_wall_the_planner_measures(kernel_cache_dir):
    # the same start at two plant times: the moving floor rises 1.2 cm per step
    reward = REWARDS["sum-moving-floor"]
    state = _start(3)
    plans = {}
    for time in (0, 4):
        problem = _problem(reward, 3, time=time)
        best, _ = _enumerate(problem, state)
        for kernel in ("compiled", "interpreted", "batched"):
            plan = DiscreteMaxMinPlanner(kernel=kernel).solve(problem, state)
            assert plan.value == pytest.approx(best, rel=1e-9)
        plans[time] = plan.value
    assert plans[4] < plans[0] - 0.5                  # the floor has come closer


def test_evaluate_measures_step_i_against_the_wall_at_time_plus_i():
    reward = ClearanceReward([MOVING_TRIANGLE, BOX], SAFETY)
    problem = _problem(reward, 3, time=5)
    state = _start(4)
    seq = problem.inputs[[4, 4, 4]]
    sets = problem.predict_sequence(state, seq)
    want = 0.0
    for i, s in enumerate(sets):
        fixed = ClearanceReward([TRIANGLE.__class__(TRIANGLE.vertices + (5 + i) * VELOCITY),
                                 BOX], SAFETY)
        want += fixed.state_values(s.center[None], s.mean_set.shape[None], s.cov[None],
                                   AUTO)[0]
    assert problem.evaluate(state, seq, distance=AUTO) == pytest.approx(want, rel=1e-12)


# -- an independent scoring of the same predicted sets ---------------------------------
def _ellipse_points(center, shape, count=6000):
    val, vec = np.linalg.eigh(shape)
    theta = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    return center + ((vec * np.sqrt(np.clip(val, 0.0, None))) @ np.vstack(
        [np.cos(theta), np.sin(theta)])).T


def _point_polygon_distance(points, vertices):
    """Distances of points to a convex polygon (0 inside), in plain numpy."""
    out = np.full(len(points), np.inf)
    inside = np.ones(len(points), dtype=bool)
    area = np.sum(vertices[:, 0] * np.roll(vertices[:, 1], -1)
                  - vertices[:, 1] * np.roll(vertices[:, 0], -1))
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0), strict=True):
        edge = b - a
        lam = np.clip((points - a) @ edge / (edge @ edge), 0.0, 1.0)
        out = np.minimum(out, np.linalg.norm(points - (a + lam[:, None] * edge), axis=1))
        cross = edge[0] * (points[:, 1] - a[1]) - edge[1] * (points[:, 0] - a[0])
        inside &= np.sign(area) * cross >= 0
    return np.where(inside, 0.0, out)


def _independent_reward(center, shape, time):
    """The sum-moving-polygon reward of one set, without the library's reward code."""
    pos_c, pos_x = center[:2], shape[:2, :2]
    pts = _ellipse_points(pos_c, pos_x)
    goal = -10.0 * float(np.max(np.sum((pts - GOAL) ** 2, axis=1)))
    triangle = TRIANGLE.vertices + time * VELOCITY
    d = min(float(np.min(_point_polygon_distance(pts, triangle))),
            float(np.min(_point_polygon_distance(pts, BOX.vertices))),
            float(np.min(np.maximum(pts[:, 1] - 0.0, 0.0))))
    clear = 0.0 if d >= SAFETY else -(1.0 + SAFETY - d) ** 2
    return goal + 2.0 * clear, d


@pytest.mark.parametrize("horizon", [1, 2, 3])
def test_enumeration_agrees_with_an_independent_numpy_scoring(horizon):
    sc = paper_scenario()
    problem = _problem(REWARDS["sum-moving-polygon"], horizon, time=2)
    robot = oracle.Robot(sc.parameters.step_size, sc.noise_cov, float(sc.bias_set.center[0]),
                         float(sc.bias_set.shape[0, 0]))
    state = _start(1)
    _, values = _enumerate(problem, state)
    compared = 0
    for seq, value in values.items():
        c, x, cov = state.center, state.mean_set.shape, state.cov
        total, ambiguous = 0.0, False
        for i in range(horizon + 1):
            r, d = _independent_reward(c, x, problem.time + i)
            total += r
            ambiguous |= abs(d - SAFETY) < 1e-4 or d < 1e-4
            if i < horizon:
                c, x, cov = oracle.predict(c, x, cov, float(problem.inputs[seq[i], 0]), robot)
        if ambiguous:
            continue
        assert total == pytest.approx(value, abs=1e-5)
        compared += 1
    assert compared >= 0.8 * len(values)


# -- the other planners ----------------------------------------------------------------
def test_multistage_measures_each_stage_at_its_time():
    # one branch (the bias bound's centre): the scenario tree is the discrete planner's
    # tree of the problem whose bias set is that point
    problem = _problem(REWARDS["sum-moving-polygon"], 3, time=2)
    point = replace(problem, bias_set=sn.Ellipsoid.point(problem.bias_set.center))
    state = _start(2)
    centre = problem.bias_set.center[None]
    for distance in ("auto", "socp"):
        plan = MultiStagePlanner(branches=centre, distance=distance).solve(problem, state)
        want = DiscreteMaxMinPlanner(kernel="batched").solve(point, state)
        assert plan.value == pytest.approx(want.value, rel=1e-7)
        assert plan.value == pytest.approx(point.evaluate(state, plan.inputs, distance=AUTO),
                                           rel=1e-7)


def test_the_continuous_planner_scores_the_moving_walls_at_their_times():
    problem = _problem(REWARDS["sum-moving-floor"], 3, time=3)
    state = _start(3)
    discrete = DiscreteMaxMinPlanner().solve(problem, state)
    plan = ContinuousPlanner(max_relinearizations=2).solve(problem, state)
    assert plan.stats["nlp"] == "symbolic reward"
    assert plan.value == pytest.approx(problem.evaluate(state, plan.inputs, distance=AUTO),
                                       rel=1e-9)
    assert plan.value >= discrete.value - 1e-9


def test_the_wall_following_nlp_uses_the_walls_at_their_times():
    moving = MovingWall(HalfPlane([0.0, 1.0], 0.0), [0.0, 0.004])
    reward = WallFollowingReward(moving, 0.05, heading_cap=np.deg2rad(20))
    state = sn.GaussianSet(sn.Ellipsoid([0.0, 0.12, 0.0], np.diag([1e-4, 1e-4, 1e-5])),
                           np.eye(3) * 1e-6)
    for time in (0, 5):
        problem = _problem(reward, 3, time=time)
        plan = ContinuousPlanner(max_relinearizations=2).solve(problem, state)
        assert plan.stats["nlp"] == "wall-following"
        assert plan.value == pytest.approx(problem.evaluate(state, plan.inputs,
                                                            distance=AUTO), rel=1e-9)
        assert plan.value >= DiscreteMaxMinPlanner().solve(problem, state).value - 1e-9


def test_time_changes_nothing_for_fixed_walls(kernel_cache_dir):
    # the same objects are scored and the kernel has no time input: fixed problems are
    # planned exactly as before the field existed
    reward = WallFollowingReward(FLOOR, 0.05)
    state = _start(5)
    plans = [DiscreteMaxMinPlanner(kernel="interpreted").solve(_problem(reward, 3, time=t),
                                                               state) for t in (0, 9)]
    assert plans[0].value == plans[1].value
    np.testing.assert_array_equal(plans[0].indices, plans[1].indices)
    problem = _problem(reward, 3, time=9)
    assert problem.stage_reward_at(2) is reward and problem.terminal_at() is reward
    seq = problem.inputs[[0, 2, 4]]
    assert problem.evaluate(state, seq) == _problem(reward, 3).evaluate(state, seq)
    from solvers.planning._level_kernel import predict_function
    names = predict_function(problem)[0].name_in()
    assert "t" not in names
    assert "t" in predict_function(_problem(REWARDS["sum-moving-floor"], 3))[0].name_in()


def test_a_bad_time_is_refused_by_name():
    from setnmpc.errors import InvalidTypeError
    with pytest.raises(InvalidTypeError) as err:
        _problem(REWARDS["goal"], 2, time=1.5)
    assert err.value.argument == "time"
