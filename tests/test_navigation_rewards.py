"""GoalReward, ClearanceReward and the reward algebra: against dense boundary sampling,
their symbolic forms against their numeric forms, sums against their parts, bad input."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import setnmpc as sn
from formulations import (
    ClearanceReward,
    GoalReward,
    HalfPlane,
    Line,
    MovingWall,
    ObstacleOverlapWarning,
    PlanningProblem,
    Polygon,
    Segment,
    SumReward,
    WallFollowingReward,
    symbolic_form,
)
from formulations.navigation_rewards import farthest_squared_distances
from formulations.rewards import WorstMemberReward
from formulations.scenarios import paper_scenario
from formulations.symbolic_rewards import NotSymbolic
from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError
from solvers.distance import distance_function

EXACT = distance_function("auto")
BOX = Polygon([[0.5, 0.5], [1.0, 0.5], [1.0, 1.2], [0.5, 1.2]])
TRIANGLE = Polygon([[-1.0, -0.2], [-0.4, -0.2], [-0.7, 0.4]])
FLOOR = HalfPlane([0.0, 1.0], -1.0)          # y <= -1
POST = Segment([1.5, -0.5], [1.5, 0.5])


def _boundary(center, shape, count=20000):
    """``count`` points on the boundary of the 2-D ellipsoid ``E(center, shape)``."""
    val, vec = np.linalg.eigh(shape)
    root = vec * np.sqrt(np.clip(val, 0.0, None))
    theta = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    return center + (root @ np.vstack([np.cos(theta), np.sin(theta)])).T


def _random_shape(rng, n=3, rank=None):
    f = rng.standard_normal((n, n)) * rng.choice([1e-3, 0.05, 0.3])
    if rank is not None:
        f[:, rank:] = 0.0
    return f @ f.T


def _sets(rng, count, n=3):
    c = rng.uniform(-1.0, 2.0, size=(count, n))
    x = np.array([_random_shape(rng, n, rank=None if i % 4 else 1) for i in range(count)])
    cov = np.array([np.diag(rng.uniform(1e-5, 1e-3, n)) for _ in range(count)])
    return c, x, cov


# -- the goal reward ---------------------------------------------------------------
def test_goal_reward_is_the_farthest_boundary_point():
    rng = np.random.default_rng(1)
    goal = GoalReward((0.3, -0.2), weight=2.5)
    c, x, cov = _sets(rng, 60)
    c[:5, :2] = (0.3, -0.2)                     # centred on the goal: the value is λ_max
    _, vec = np.linalg.eigh(x[7, :2, :2])
    c[7, :2] = np.array([0.3, -0.2]) + 1e-3 * vec[:, 0]   # orthogonal to the top axis
    exact = goal.state_values(c, x, cov, EXACT)
    for b in range(len(c)):
        pts = _boundary(c[b, :2], x[b, :2, :2])
        sampled = -2.5 * np.max(np.sum((pts - (0.3, -0.2)) ** 2, axis=1))
        scale = max(1.0, abs(exact[b]))
        assert sampled >= exact[b] - 1e-12 * scale        # never beyond the exact worst
        assert sampled - exact[b] <= 1e-6 * scale


def test_farthest_distance_in_three_dimensions_against_sampling():
    rng = np.random.default_rng(2)
    for _ in range(20):
        shape = _random_shape(rng)
        offset = rng.standard_normal(3) * rng.choice([0.0, 0.1, 1.0])
        exact = farthest_squared_distances(offset[None], shape[None])[0]
        v = rng.standard_normal((200000, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        val, vec = np.linalg.eigh(shape)
        pts = offset + v @ (vec * np.sqrt(np.clip(val, 0, None))).T
        sampled = np.max(np.sum(pts**2, axis=1))
        assert sampled <= exact * (1 + 1e-12) + 1e-15
        assert exact - sampled <= 1e-3 * max(exact, 1e-12)


def test_goal_reward_declares_bounds_and_dimension():
    goal = GoalReward((1.0, 2.0), position=(1, 2))
    assert goal.state_sup == 0.0 and goal.input_sup == 0.0
    assert goal.required_dim() == 3
    rng = np.random.default_rng(3)
    c, x, cov = _sets(rng, 8)
    lo, hi = goal.state_bounds(c, x, cov, EXACT, EXACT)
    np.testing.assert_array_equal(lo, goal.state_values(c, x, cov, EXACT))
    np.testing.assert_array_equal(hi, lo)
    assert np.all(lo <= 0.0)


# -- the clearance reward ------------------------------------------------------------
def _sampled_distance(center, shape, walls):
    """Minimum over boundary points of their distance to the walls (0 if the centre is in)."""
    pts = _boundary(center, shape, 8000)
    inside = any(bool(w.contains(center)) for w in walls)
    # a point of an edge inside the ellipse (a segment crossing it, a corner poking in)
    ellipse = sn.Ellipsoid(center, shape)
    lam = np.linspace(0.0, 1.0, 4001)[:, None]
    for w in walls:
        verts = getattr(w, "vertices", None)
        if verts is not None:
            ends = zip(verts, np.roll(verts, -1, axis=0), strict=True)
            inside |= any(bool(np.any(ellipse.contains(a + lam * (b - a)))) for a, b in ends)
    return 0.0 if inside else min(float(np.min(w.distance_to(pts))) for w in walls)


def test_clearance_reward_against_sampled_distances():
    rng = np.random.default_rng(4)
    walls = [BOX, TRIANGLE, FLOOR, POST]
    reward = ClearanceReward(walls, 0.2, penalty_value=1.5)
    c, x, cov = _sets(rng, 80)
    got = reward.state_values(c, x, cov, EXACT)
    checked = 0
    for b in range(len(c)):
        d = _sampled_distance(c[b, :2], x[b, :2, :2], walls)
        if abs(d - 0.2) < 1e-4 or d == 0.0:
            continue                                 # the branch is decided by round-off
        want = 0.0 if d >= 0.2 else -(1.5 + 0.2 - d) ** 2
        # the sampled distance is at least the exact one: the sampled reward never worse
        assert want >= got[b] - 1e-12
        assert want - got[b] <= 1e-5
        checked += 1
    assert checked > 40
    assert np.any(got < 0) and np.any(got == 0)


def test_clearance_penalty_matches_the_wall_following_penalty():
    # below s, r = −(C + (s − d) + δ)²: the wall-following reward without its heading term
    rng = np.random.default_rng(5)
    c, x, cov = _sets(rng, 40)
    wall = HalfPlane([0.0, 1.0], 0.3)
    clear = ClearanceReward(wall, 0.25, kappa=1.5)
    follow = WallFollowingReward(wall, 0.25, alpha=0.0, heading_index=None, kappa=1.5)
    r_clear = clear.state_values(c, x, cov, EXACT)
    r_follow = follow.state_values(c, x, cov, EXACT)
    d = EXACT(*follow.measured_ellipsoids(c, x, cov), wall)
    below = d < 0.25                                # the penalty branch
    assert np.any(below) and np.any(~below)
    np.testing.assert_allclose(r_clear[below], r_follow[below], rtol=1e-12)
    np.testing.assert_array_equal(r_clear[~below], 0.0)


def test_clearance_bounds_enclose_the_value():
    rng = np.random.default_rng(6)
    reward = ClearanceReward([BOX, FLOOR, POST], 0.2)
    c, x, cov = _sets(rng, 60)
    value = reward.state_values(c, x, cov, EXACT)
    lo, hi = reward.state_bounds(c, x, cov, distance_function("ball"),
                                 distance_function("sampled"))
    assert np.all(lo <= value + 1e-12) and np.all(value <= hi + 1e-12)
    assert reward.state_sup == 0.0 and np.all(value <= 0.0)


# -- symbolic forms equal numeric forms ----------------------------------------------
def _symbolic_values(reward, c, x, cov, time=None):
    n = c.shape[1]
    cs, xs, covs = ca.SX.sym("c", n), ca.SX.sym("X", n, n), ca.SX.sym("C", n, n)
    t = ca.SX.sym("t")
    fun = ca.Function("r", [cs, xs, covs, t], [symbolic_form(reward, cs, xs, covs, t)])
    return np.array([float(fun(c[b], x[b], cov[b], 0.0 if time is None else time))
                     for b in range(len(c))])


MOVING = MovingWall(Polygon([[0.0, 0.0], [0.4, 0.0], [0.2, 0.3]]), [0.05, -0.02])

REWARDS = {
    "goal": GoalReward((0.2, 0.4), weight=3.0),
    "goal-1d": GoalReward((0.5,), position=(2,)),
    "clearance": ClearanceReward([BOX, FLOOR, POST, Line([1.0, 1.0], 2.5)], 0.2, kappa=2.0),
    "clearance-flat": ClearanceReward(TRIANGLE, 0.1, penalty="flat"),
    "clearance-moving": ClearanceReward([FLOOR, MOVING], 0.15),
    "sum": GoalReward((0.2, 0.4)) + 0.5 * ClearanceReward([BOX, MOVING], 0.2),
    "following-moving": WallFollowingReward(MovingWall(HalfPlane([0.0, 1.0], -0.3),
                                                       [0.0, 0.01]), 0.1),
}


@pytest.mark.parametrize("name", sorted(REWARDS))
@pytest.mark.parametrize("time", [0, 7])
def test_symbolic_form_equals_the_numeric_form(name, time):
    reward = REWARDS[name]
    rng = np.random.default_rng(7)
    c, x, cov = _sets(rng, 40)
    numeric = reward.at_time(time).state_values(c, x, cov, EXACT)
    symbolic = _symbolic_values(reward, c, x, cov, time)
    np.testing.assert_allclose(symbolic, numeric, rtol=1e-9, atol=1e-10)


# -- sums and multiples ---------------------------------------------------------------
def test_sums_and_multiples_are_the_sums_of_their_parts():
    rng = np.random.default_rng(8)
    goal = GoalReward((0.0, 0.5))
    clear = ClearanceReward([BOX, FLOOR], 0.2)
    follow = WallFollowingReward(HalfPlane([0.0, 1.0], -2.0), 0.1)
    total = goal + 2.0 * clear + follow * 0.5
    assert isinstance(total, SumReward) and len(total.parts) == 3
    c, x, cov = _sets(rng, 30)
    want = (goal.state_values(c, x, cov, EXACT) + 2.0 * clear.state_values(c, x, cov, EXACT)
            + 0.5 * follow.state_values(c, x, cov, EXACT))
    np.testing.assert_allclose(total.state_values(c, x, cov, EXACT), want, rtol=1e-13)
    assert total.state_sup == pytest.approx(0.0 + 0.0 + 0.5 * follow.state_sup)
    assert total.input_sup == 0.0
    assert total.required_dim() == 3                # the wall-following heading index
    lo, hi = total.state_bounds(c, x, cov, distance_function("ball"),
                                distance_function("sampled"))
    value = total.state_values(c, x, cov, EXACT)
    assert np.all(lo <= value + 1e-12) and np.all(value <= hi + 1e-12)
    assert sum([goal, clear]) == goal + clear
    assert (3.0 * (2.0 * goal)).weights == (6.0,)
    assert (np.float64(2.0) * goal).weights == (2.0,)
    assert (2.0 * (goal + 3.0 * goal)).weights == (2.0, 6.0)


def test_a_sum_is_symbolic_only_when_every_part_is():
    part = WorstMemberReward(member_reward=lambda m, c: -m[:, 0] ** 2, state_sup=0.0)
    total = GoalReward((0.0, 0.0)) + part
    c, x, cov = ca.SX.sym("c", 3), ca.SX.sym("X", 3, 3), ca.SX.sym("C", 3, 3)
    with pytest.raises(NotSymbolic, match=r"part 1 of the sum \(WorstMemberReward\)"):
        symbolic_form(total, c, x, cov)
    assert total.state_bounds(np.zeros((1, 3)), np.zeros((1, 3, 3)), np.zeros((1, 3, 3)),
                              EXACT, EXACT) is None
    assert total.state_sup == 0.0


def test_bad_operands_and_weights_are_refused_by_name():
    goal = GoalReward((0.0, 0.0))
    with pytest.raises(InvalidTypeError) as err:
        goal + 3
    assert err.value.argument == "other"
    for weight in (0.0, -1.0, np.inf, np.nan):
        with pytest.raises(InvalidInputError) as err:
            weight * goal
        assert err.value.argument == "weight"
    with pytest.raises(InvalidTypeError) as err:
        goal * goal
    assert err.value.argument == "weight"
    with pytest.raises(InvalidTypeError) as err:
        goal * "2"
    assert err.value.argument == "weight"


def test_bad_goals_and_walls_are_refused_by_name():
    with pytest.raises(DimensionError) as err:
        GoalReward((1.0, 2.0, 3.0))
    assert err.value.argument == "goal"
    with pytest.raises(InvalidInputError) as err:
        GoalReward((1.0, np.nan))
    assert err.value.argument == "goal"
    with pytest.raises(InvalidInputError) as err:
        GoalReward((1.0, 2.0), weight=0.0)
    assert err.value.argument == "weight"
    with pytest.raises(DimensionError) as err:
        ClearanceReward(BOX, 0.1, position=(0, 1, 2))
    assert err.value.argument == "position"
    with pytest.raises(InvalidTypeError) as err:
        ClearanceReward([BOX, "wall"], 0.1)
    assert err.value.argument == "walls"


def _problem(reward, horizon=2, **fields):
    sc = paper_scenario()
    return PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                           horizon=horizon, stage_reward=reward, inputs=sc.inputs, **fields)


def test_a_sum_reading_states_the_model_lacks_is_refused_naming_the_part():
    total = ClearanceReward(BOX, 0.1) + GoalReward((0.0, 0.0), position=(0, 3))
    with pytest.raises(DimensionError, match=r"part 1, GoalReward") as err:
        _problem(total)
    assert err.value.argument == "stage_reward"
    with pytest.raises(DimensionError) as err:
        _problem(ClearanceReward(BOX, 0.1), terminal_reward=total)
    assert err.value.argument == "terminal_reward"


def test_a_goal_and_a_sum_serve_as_terminal_rewards():
    sc = paper_scenario()
    stage = ClearanceReward([FLOOR], 0.05)
    terminal = 5.0 * GoalReward((0.05, 0.1)) + stage
    problem = _problem(stage, horizon=3, terminal_reward=terminal)
    seq = np.array([sc.inputs[0], 0.0, sc.inputs[-1]])
    state = sc.initial_set
    sets = problem.predict_sequence(state, seq)
    final = sets[-1]
    c, x, cov = final.center[None], final.mean_set.shape[None], final.cov[None]
    want = terminal.state_values(c, x, cov, EXACT)[0] + sum(
        stage.state_values(s.center[None], s.mean_set.shape[None], s.cov[None], EXACT)[0]
        for s in sets[:-1])
    assert problem.evaluate(state, seq, distance=EXACT) == pytest.approx(want, rel=1e-12)


# -- a start that meets an obstacle --------------------------------------------------
def test_a_start_inside_an_obstacle_is_named():
    problem = _problem(GoalReward((0.0, 0.0)) + ClearanceReward([FLOOR, BOX], 0.1))
    inside = sn.GaussianSet(sn.Ellipsoid([0.7, 0.8, 0.0], np.diag([1e-3, 1e-3, 1e-4])),
                            np.eye(3) * 1e-6)
    touching = sn.GaussianSet(sn.Ellipsoid([0.7, 0.45, 0.0], np.diag([0.01, 0.01, 1e-4])),
                              np.eye(3) * 1e-6)
    clear = sn.GaussianSet(sn.Ellipsoid([0.0, 0.0, 0.0], np.diag([1e-3, 1e-3, 1e-4])),
                           np.eye(3) * 1e-6)
    for state in (inside, touching):
        with pytest.warns(ObstacleOverlapWarning, match=r"Polygon\(vertices"):
            found = problem.check_initial_set(state)
        assert len(found) == 1
        with pytest.raises(InvalidInputError, match="intersects") as err:
            problem.check_initial_set(state, strict=True)
        assert err.value.argument == "state_set"
    assert problem.check_initial_set(clear, strict=True) == []


def test_a_moving_obstacle_is_checked_where_it_is_at_the_start_time():
    moving = MovingWall(Polygon([[0.0, 0.0], [0.2, 0.0], [0.2, 0.2], [0.0, 0.2]]), [0.1, 0.0])
    state = sn.GaussianSet(sn.Ellipsoid([0.6, 0.1, 0.0], np.diag([1e-4, 1e-4, 1e-4])),
                           np.eye(3) * 1e-6)
    assert _problem(ClearanceReward(moving, 0.1)).check_initial_set(state, strict=True) == []
    with pytest.warns(ObstacleOverlapWarning, match="at time 5"):
        _problem(ClearanceReward(moving, 0.1), time=5).check_initial_set(state)
