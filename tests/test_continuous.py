"""The continuous-input planner against the discrete planner and a fine grid over the box."""

import numpy as np
import pytest

import setnmpc as sn
from formulations import HalfPlane, Line, Polygon, Segment, Walls
from formulations.planning import PlanningProblem
from formulations.rewards import SetReward, WallFollowingReward, WorstMemberReward
from formulations.scenarios import paper_scenario
from solvers import ContinuousPlanner, DiscreteMaxMinPlanner
from solvers.distance import distance_function

WALL = HalfPlane([0.0, 1.0], 0.0)  # the robot walks at y > 0, the wall is y <= 0
LIMIT = np.deg2rad(4.0)
SAFETY = 0.05
ALPHA = 2e-3
DISTANCE = distance_function("auto")


def make_problem(horizon, wall=WALL, bounds=True, **reward_options):
    sc = paper_scenario()
    options = {"heading_cap": np.deg2rad(20), **reward_options}
    reward = WallFollowingReward(wall=wall, safety_distance=SAFETY, alpha=ALPHA, **options)
    return PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                           horizon=horizon, stage_reward=reward, inputs=sc.inputs,
                           input_bounds=(np.array([-LIMIT]), np.array([LIMIT])) if bounds
                           else None)


def start(y, heading_deg, x=0.0):
    sc = paper_scenario()
    return sn.GaussianSet(sn.Ellipsoid([x, y, np.deg2rad(heading_deg)],
                                       sc.initial_set.mean_set.shape), sc.initial_set.cov)


# (near the wall, constraint active), (12 cm, the paper's start), (far from it),
# (heading towards it), (close and turning away)
STARTS = {"near": start(0.065, 3.0), "paper": start(0.12, 0.0), "far": start(0.3, 0.0),
          "towards": start(0.09, -15.0), "away": start(0.07, -10.0)}


def grid_values(problem, state, grid):
    """True values of every sequence on ``grid`` (rows), batched as in ``evaluate``."""
    n = len(grid)
    c = np.repeat(state.center[None], n, axis=0)
    x = np.repeat(state.mean_set.shape[None], n, axis=0)
    cov = np.repeat(state.cov[None], n, axis=0)
    reward = problem.stage_reward
    total = reward.state_values(c, x, cov, DISTANCE)
    for i in range(problem.horizon):
        c, x, cov = problem.predict_step(c, x, cov, grid[:, i:i + 1], i + 1)
        last = i == problem.horizon - 1
        if not last:
            total = total + reward.state_values(c, x, cov, DISTANCE)
    return total + problem.terminal.state_values(c, x, cov, DISTANCE)


def grid_tolerance(horizon, planner):
    """How far below the box maximum a converged plan may legitimately lie.

    Per stage: the smoothing of ``|φ|`` moves the optimum at a kink of the heading
    term by about ``ε`` and costs at most ``α ε``; the constraint margin costs at
    most ``|∂r/∂d| · margin = 2 d · margin`` (``d ≤ 0.3 m`` here). The grid cannot
    beat the box maximum, so its spacing does not enter this direction.
    """
    return horizon * (ALPHA * planner.smoothing + 2 * 0.3 * planner.margin)


@pytest.fixture(scope="module")
def planner():
    return ContinuousPlanner()


@pytest.mark.parametrize("name", sorted(STARTS))
@pytest.mark.parametrize("horizon", [2, 3])
def test_at_least_the_discrete_value(planner, name, horizon):
    problem = make_problem(horizon)
    state = STARTS[name]
    discrete = DiscreteMaxMinPlanner(distance="auto").solve(problem, state)
    for warm in (None, discrete.inputs):
        plan = planner.solve(problem, state, warm_start=warm)
        assert plan.value >= discrete.value - 1e-12 * abs(discrete.value)  # kernel round-off
        assert plan.status == "locally_optimal", plan.stats
        assert plan.value == pytest.approx(problem.evaluate(state, plan.inputs, DISTANCE),
                                           rel=1e-12, abs=1e-15)
        assert np.all(np.abs(plan.inputs) <= LIMIT)
        assert plan.inputs.shape == (horizon,)
        # IPOPT's own solution, not only the fallback to the warm start (an interior
        # point method stops ~1e-9 inside an active bound, hence the slack)
        assert plan.stats["nlp_value"] >= discrete.value - 1e-9
        if plan.stats["used_warm_start"]:
            assert plan.value == plan.stats["warm_start_value"]
    assert plan.stats["nlp_cached"]


@pytest.mark.parametrize(("horizon", "points"), [(1, 161), (2, 41)])
@pytest.mark.parametrize("name", ["near", "towards", "away", "far"])
@pytest.mark.parametrize("wall", [WALL, Segment([-5.0, 0.0], [5.0, 0.0])],
                         ids=["halfplane", "segment"])
def test_matches_a_fine_grid(planner, horizon, points, name, wall):
    problem = make_problem(horizon, wall=wall)
    state = STARTS[name]
    axis = np.linspace(-LIMIT, LIMIT, points)
    grid = np.array(np.meshgrid(*[axis] * horizon, indexing="ij")).reshape(horizon, -1).T
    values = grid_values(problem, state, grid)
    best = int(np.argmax(values))
    # the batched scoring is the true reward
    assert values[best] == pytest.approx(problem.evaluate(state, grid[best], DISTANCE),
                                         rel=1e-12, abs=1e-15)
    plan = planner.solve(problem, state)
    assert plan.status == "locally_optimal"
    assert plan.value >= values[best] - grid_tolerance(horizon, planner)


def test_polygon_wall_matches_the_half_plane():
    """A wide block below y = 0 is the half-plane wall where the robot walks."""
    block = Polygon([[-5.0, 0.0], [5.0, 0.0], [5.0, -1.0], [-5.0, -1.0]])
    planner = ContinuousPlanner()
    for name in ("near", "towards"):
        ref = planner.solve(make_problem(2), STARTS[name])
        plan = planner.solve(make_problem(2, wall=block), STARTS[name])
        assert plan.status == "locally_optimal"
        # the dual's regularised root √(aᵀPa + ε²) is at most ε more conservative
        assert plan.value == pytest.approx(ref.value, abs=2 * 2 * 0.3 * planner.root_smoothing)


def test_union_and_line_walls_are_safe_and_beat_the_discrete_plan():
    walls = Walls([WALL, Segment([0.3, 0.02], [0.6, 0.02])])
    for wall in (walls, Line([0.0, 1.0], 0.0)):
        problem = make_problem(3, wall=wall)
        state = STARTS["paper"]
        discrete = DiscreteMaxMinPlanner(distance="auto").solve(problem, state)
        plan = ContinuousPlanner().solve(problem, state)
        assert plan.value >= discrete.value - 1e-12 * abs(discrete.value)  # kernel round-off
        reward = problem.stage_reward
        for s in plan.predicted[1:]:
            pos_c, pos_x = reward.measured_ellipsoids(s.center[None], s.mean_set.shape[None],
                                                      s.cov[None])
            assert DISTANCE(pos_c, pos_x, wall)[0] >= SAFETY


def test_safety_constraint_holds_along_the_plan(planner):
    problem = make_problem(3, use="set", kappa=2.0)
    plan = planner.solve(problem, start(0.12, -15.0))
    reward = problem.stage_reward
    for s in plan.predicted[1:]:
        pos_c, pos_x = reward.measured_ellipsoids(s.center[None], s.mean_set.shape[None],
                                                  s.cov[None])
        assert DISTANCE(pos_c, pos_x, WALL)[0] >= SAFETY
        assert abs(s.center[2]) <= np.deg2rad(20)
    assert plan.stats["safety_violation"] <= 0.0
    assert plan.stats["heading_violation"] <= 0.0


def test_unavoidable_violation_is_reported_not_hidden(planner):
    # the 2σ-enlarged set is already inside the safety distance and keeps growing
    problem = make_problem(3, use="set", kappa=2.0)
    state = start(0.09, -15.0)
    plan = planner.solve(problem, state)
    discrete = DiscreteMaxMinPlanner(distance="auto").solve(problem, state)
    assert plan.value >= discrete.value - 1e-12 * abs(discrete.value)
    assert plan.stats["safety_violation"] > 0.01


def test_non_convergence_is_reported():
    problem = make_problem(3)
    state = STARTS["near"]
    plan = ContinuousPlanner(max_iterations=1).solve(problem, state)
    assert plan.status.startswith("not_converged")
    assert plan.status != "locally_optimal"
    assert plan.stats["ipopt_success"] is False
    assert plan.stats["ipopt_status"] == "Maximum_Iterations_Exceeded"
    assert plan.value >= plan.stats["warm_start_value"]  # still the best candidate


def test_relinearization_limit_is_reported():
    plan = ContinuousPlanner(max_relinearizations=1, input_tol=1e-300).solve(
        make_problem(2), STARTS["near"])
    assert plan.status == "not_converged: relinearization limit"
    assert plan.stats["relinearizations"] == 1


def test_without_relinearization_and_without_a_discrete_set():
    sc = paper_scenario()
    reward = WallFollowingReward(wall=WALL, safety_distance=SAFETY, alpha=ALPHA)
    problem = PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                              horizon=2, stage_reward=reward,
                              input_bounds=(np.array([-LIMIT]), np.array([LIMIT])))
    plan = ContinuousPlanner(relinearize=False).solve(problem, STARTS["paper"])
    assert plan.stats["relinearizations"] == 1
    assert plan.stats["nodes_evaluated"] == 0  # no discrete warm start: the box centre
    assert plan.value >= problem.evaluate(STARTS["paper"], np.zeros(2), DISTANCE)


def _symbolic_reward_missing():
    sc = paper_scenario()
    return PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                           horizon=2, stage_reward=WorstMemberReward(lambda m, c: -m[:, 1]),
                           input_bounds=(np.array([-LIMIT]), np.array([LIMIT])))


@pytest.mark.parametrize(("case", "error", "argument", "match"), [
    pytest.param(lambda p: (make_problem(2, bounds=False), STARTS["paper"], None),
                 sn.InvalidInputError, "problem", "problem.input_bounds is None",
                 id="no-input-bounds"),
    pytest.param(lambda p: ("problem", STARTS["paper"], None), sn.InvalidTypeError,
                 "problem", "PlanningProblem", id="problem-not-a-problem"),
    pytest.param(lambda p: (p, np.zeros(3), None), sn.InvalidTypeError, "state_set",
                 "GaussianSet", id="state-not-a-set"),
    pytest.param(lambda p: (p, STARTS["paper"], [0.0, 0.0, 0.0]), sn.InvalidInputError,
                 "warm_start", "shape", id="warm-start-too-long"),
    pytest.param(lambda p: (p, STARTS["paper"], [0.0, 2 * LIMIT]), sn.InvalidInputError,
                 "warm_start", "input_bounds", id="warm-start-out-of-bounds"),
    pytest.param(lambda p: (p, STARTS["paper"], [0.0, np.nan]), sn.InvalidInputError,
                 "warm_start", "finite", id="warm-start-nan"),
    pytest.param(lambda p: (_symbolic_reward_missing(), STARTS["paper"], None),
                 sn.InvalidInputError, "problem",
                 "state themselves symbolically: WorstMemberReward", id="reward-not-symbolic"),
])
def test_bad_solve_arguments_are_refused_by_name(planner, case, error, argument, match):
    problem, state, warm_start = case(make_problem(2))
    with pytest.raises(error, match=match) as info:
        planner.solve(problem, state, warm_start=warm_start)
    assert type(info.value) is error
    assert info.value.argument == argument


@pytest.mark.parametrize(("kwargs", "error", "argument"), [
    ({"max_iterations": 0}, sn.InvalidInputError, "max_iterations"),
    ({"tol": -1.0}, sn.InvalidInputError, "tol"),
    ({"max_relinearizations": 1.5}, sn.InvalidInputError, "max_relinearizations"),
    ({"smoothing": 0.0}, sn.InvalidInputError, "smoothing"),
    ({"margin": -1.0}, sn.InvalidInputError, "margin"),
    ({"violation_weight": np.inf}, sn.InvalidInputError, "violation_weight"),
    ({"distance": "nearest"}, sn.InvalidInputError, "distance"),
    ({"ipopt_options": ["tol"]}, sn.InvalidTypeError, "ipopt_options"),
], ids=lambda v: next(iter(v)) if isinstance(v, dict) else None)
def test_bad_planner_settings_are_refused_by_name(kwargs, error, argument):
    with pytest.raises(error, match=argument) as info:
        ContinuousPlanner(**kwargs)
    assert type(info.value) is error
    assert info.value.argument == argument


def test_mx_model():
    sc = paper_scenario(symbolic="MX")
    reward = WallFollowingReward(wall=WALL, safety_distance=SAFETY, alpha=ALPHA)
    problem = PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                              horizon=2, stage_reward=reward, inputs=sc.inputs,
                              input_bounds=(np.array([-LIMIT]), np.array([LIMIT])))
    sx_plan = ContinuousPlanner().solve(make_problem(2, heading_cap=None), STARTS["near"])
    plan = ContinuousPlanner().solve(problem, STARTS["near"])
    assert plan.status == "locally_optimal"
    assert plan.value == pytest.approx(sx_plan.value, rel=1e-9)


class TrackingReward(SetReward):
    """Worst member's squared distance to the line y = 0.1, and a tight mean set.

    ``r(S) = −(|c_y − 0.1| + √X_yy)² − tr C``: stated in numpy and symbolically.
    """

    state_sup = 0.0

    def state_values(self, centers, shapes, covs, distance):
        worst = np.abs(centers[:, 1] - 0.1) + np.sqrt(np.clip(shapes[:, 1, 1], 0, None))
        return -(worst**2) - np.trace(covs, axis1=1, axis2=2)

    def symbolic(self, center, shape, cov):
        import casadi as ca

        worst = ca.fabs(center[1] - 0.1) + ca.sqrt(ca.fmax(shape[1, 1], 0.0))
        return -(worst**2) - ca.trace(cov)


def test_any_symbolic_reward_is_maximised_over_the_box():
    sc = paper_scenario()
    problem = PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                              horizon=2, stage_reward=TrackingReward(), inputs=sc.inputs,
                              input_bounds=(np.array([-LIMIT]), np.array([LIMIT])))
    state = start(0.08, 10.0)
    plan = ContinuousPlanner().solve(problem, state)
    assert plan.stats["nlp"] == "symbolic reward"
    assert plan.status == "locally_optimal"
    assert plan.value == pytest.approx(problem.evaluate(state, plan.inputs), rel=1e-12)
    discrete = DiscreteMaxMinPlanner().solve(problem, state)
    assert plan.value >= discrete.value - 1e-12 * abs(discrete.value)
    # a fine grid over the box: the local optimum is the best grid point, up to its spacing
    axis = np.linspace(-LIMIT, LIMIT, 41)
    grid = np.array([[a, b] for a in axis for b in axis])
    best = max(problem.evaluate(state, g) for g in grid[::7])
    assert plan.value >= best - 1e-9


@pytest.mark.parametrize("wall", [WALL, Polygon([[-5.0, 0.0], [5.0, 0.0], [5.0, -1.0],
                                                 [-5.0, -1.0]])])
def test_converges_where_the_safety_distance_binds(wall):
    """Starts 6.5-8 cm from the wall: with the heading kink smoothed at 1e-4 rad IPOPT
    needed up to 320 iterations there and stopped at max_iter once."""
    planner = ContinuousPlanner()
    for y in (0.065, 0.07, 0.075, 0.08):
        plan = planner.solve(make_problem(2, wall=wall), start(y, 0.0))
        assert plan.status == "locally_optimal", (y, plan.status)
        assert plan.stats["ipopt_iterations"] < 150, (y, plan.stats["ipopt_iterations"])
