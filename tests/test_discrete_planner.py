"""The discrete max–min planner against brute-force enumeration of all sequences."""

import itertools

import numpy as np
import pytest

import setnmpc as sn
from formulations.planning import ScheduledMeasurement
from solvers import DiscreteMaxMinPlanner
from solvers.planning import PlanningError
from tests import oracle_planner as oracle
from tests.planning_cases import halfplane_distance, random_start, robot_problem


def brute_force(problem, state, distance):
    best = -np.inf
    values = {}
    for seq in itertools.product(range(len(problem.inputs)), repeat=problem.horizon):
        v = problem.evaluate(state, problem.inputs[list(seq)], distance=distance)
        values[seq] = v
        best = max(best, v)
    return best, values


CASES = [(3, "graded", "set", 0.0), (3, "flat", "set", 0.0), (2, "graded", "mean", 0.0),
         (3, "graded", "mean", 3.0), (4, "graded", "set", 0.0)]


@pytest.mark.parametrize(("horizon", "penalty", "use", "kappa"), CASES)
@pytest.mark.parametrize("prune", [True, False])
def test_planner_equals_enumeration(horizon, penalty, use, kappa, prune):
    _, problem = robot_problem(horizon, penalty=penalty, use=use, kappa=kappa)
    rng = np.random.default_rng(horizon * 10 + len(penalty))
    starts = [random_start(rng, near_wall=True), random_start(rng, near_wall=False)]
    for state in starts:
        best, values = brute_force(problem, state, halfplane_distance)
        plan = DiscreteMaxMinPlanner(distance=halfplane_distance, prune=prune).solve(problem,
                                                                                      state)
        assert plan.value == pytest.approx(best, rel=1e-12, abs=1e-15)
        # The returned sequence is optimal, and its value is the reported value.
        assert values[tuple(plan.indices)] == pytest.approx(best, rel=1e-12, abs=1e-15)
        assert plan.stats["nodes_evaluated"] > 0
        if not prune:
            assert plan.stats["nodes_pruned"] == 0


ORACLE_CASES = [("graded", "set", 0.0), ("flat", "set", 0.0), ("graded", "mean", 3.0),
                ("graded", "set", 2.0)]


@pytest.mark.parametrize("horizon", [1, 2, 3, 4])
@pytest.mark.parametrize(("penalty", "use", "kappa"), ORACLE_CASES)
def test_planner_equals_enumeration_by_an_independent_oracle(horizon, penalty, use, kappa):
    """Every sequence scored by tests/oracle_planner.py (numpy only: its own fit,
    covariance propagation, trace-optimal outer sum and closed-form reward), not by
    problem.evaluate, which predicts with the planner's own code."""
    sc, problem = robot_problem(horizon, penalty=penalty, use=use, kappa=kappa)
    robot = oracle.Robot(sc.parameters.step_size, sc.noise_cov, float(sc.bias_set.center[0]),
                         float(sc.bias_set.shape[0, 0]))
    r = problem.stage_reward
    assert (r.wall.normal.tolist(), r.wall.offset) == ([0.0, 1.0], 0.0)
    assert (problem.points_per_axis, problem.jacobian_weight, problem.inflate) == (1, 1.0, False)
    rw = oracle.Reward(r.safety_distance, r.alpha, r.penalty, r.penalty_value, r.heading_cap,
                       r.use, r.kappa)
    rng = np.random.default_rng(200 + 10 * horizon + len(penalty) + int(kappa))
    inputs = np.asarray(problem.inputs, float).reshape(-1)
    for state in (random_start(rng, near_wall=True), random_start(rng, near_wall=False)):
        values = oracle.enumerate_values(state.center, state.mean_set.shape, state.cov, inputs,
                                         horizon, robot, rw)
        best = max(values.values())
        for distance in ("auto", halfplane_distance):
            plan = DiscreteMaxMinPlanner(distance=distance).solve(problem, state)
            assert plan.value == pytest.approx(best, rel=1e-9, abs=1e-15)
            assert values[tuple(plan.indices)] == pytest.approx(best, rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("method", ["auto", "center", "ball", "sampled"])
def test_planner_with_library_distances_equals_enumeration(method):
    from solvers.distance import distance_function

    _, problem = robot_problem(3)
    rng = np.random.default_rng(7)
    state = random_start(rng)
    best, _ = brute_force(problem, state, distance_function(method))
    plan = DiscreteMaxMinPlanner(distance=method).solve(problem, state)
    assert plan.value == pytest.approx(best, rel=1e-12, abs=1e-15)


def test_socp_planner_matches_enumeration_at_solver_accuracy():
    _, problem = robot_problem(2)
    state = random_start(np.random.default_rng(3))
    best, _ = brute_force(problem, state, halfplane_distance)
    plan = DiscreteMaxMinPlanner(distance="socp").solve(problem, state)
    # The SOCP is solved by an interior-point method: agreement at its accuracy.
    assert plan.value == pytest.approx(best, rel=1e-7, abs=1e-9)
    assert plan.stats["exact_solves"] > 0


def test_pruning_saves_work_and_bounds_skip_exact_solves():
    _, problem = robot_problem(4)
    # Close to the wall and heading into it: many branches violate, and their
    # penalty lets branch and bound drop them before their subtrees are predicted.
    state = sn.GaussianSet(sn.Ellipsoid([0.0, 0.07, np.deg2rad(-10)], np.diag([1e-4, 1e-4, 0])),
                           np.diag([1e-4, 1e-4, 1e-4]))
    # The batched path: a greedy dive gives the first incumbent.
    full = DiscreteMaxMinPlanner(prune=False, kernel="batched").solve(problem, state)
    pruned = DiscreteMaxMinPlanner(kernel="batched").solve(problem, state)
    bounded = DiscreteMaxMinPlanner(distance_bounds=True, kernel="batched").solve(problem, state)
    assert pruned.value == pytest.approx(full.value, rel=1e-12)
    assert bounded.value == pytest.approx(full.value, rel=1e-12)
    assert full.stats["nodes_evaluated"] == full.stats["tree_size"]
    assert pruned.stats["nodes_evaluated"] < full.stats["nodes_evaluated"]
    assert bounded.stats["exact_solves"] < pruned.stats["exact_solves"]
    assert bounded.stats["approximate_evaluations"] > 0
    # The kernel path skips the dive on small trees; a warm start still prunes.
    kernel = DiscreteMaxMinPlanner().solve(problem, state)
    warm = DiscreteMaxMinPlanner().solve(problem, state, warm_start=full.indices)
    assert kernel.value == pytest.approx(full.value, rel=1e-12)
    assert warm.value == pytest.approx(full.value, rel=1e-12)
    assert warm.stats["nodes_evaluated"] < kernel.stats["nodes_evaluated"]


def test_warm_start_from_the_shifted_plan():
    _, problem = robot_problem(3)
    state = random_start(np.random.default_rng(5))
    planner = DiscreteMaxMinPlanner(distance=halfplane_distance)
    first = planner.solve(problem, state)
    second = planner.solve(problem, first.predicted[1])
    cold = DiscreteMaxMinPlanner(distance=halfplane_distance).solve(problem, first.predicted[1])
    assert second.value == pytest.approx(cold.value, rel=1e-12)
    explicit = planner.solve(problem, state, warm_start=[0, 0, 0])
    assert explicit.value == pytest.approx(first.value, rel=1e-12)
    with pytest.raises(ValueError, match="warm_start"):
        planner.solve(problem, state, warm_start=[9, 9, 9])


def test_measurement_aware_prediction_matches_a_filter_update_for_any_value():
    sc, problem = robot_problem(3)
    meas = ScheduledMeasurement(2, "ranges", sc.measurement_noise_cov)
    _, aware = robot_problem(3, measurements=[meas])
    state = random_start(np.random.default_rng(2))
    u = problem.inputs[[1, 3, 2]]
    plain = problem.predict_sequence(state, u)
    with_update = aware.predict_sequence(state, u)
    rng = np.random.default_rng(0)
    for _ in range(3):
        z = sc.model.measure(plain[2].center, "ranges") + rng.normal(0, 0.05, 3)
        filtered = sn.update(plain[2], sc.model, z, "ranges", sc.measurement_noise_cov,
                             inflate=False)        # as the planner's (inflate=False)
        assert np.allclose(with_update[2].mean_set.shape, filtered.mean_set.shape,
                           rtol=1e-10, atol=1e-16)
        assert np.allclose(with_update[2].cov, filtered.cov, rtol=1e-10, atol=1e-16)
    # The update shrinks the uncertainty the planner sees afterwards.
    assert with_update[3].mean_set.trace < plain[3].mean_set.trace
    assert np.trace(with_update[3].cov) < np.trace(plain[3].cov)


def test_set_reward_uses_the_worst_members_distance():
    # Independent check of the max–min lifting of the safety distance: the set's
    # distance is the smallest distance of any member mean (sampled densely, plus the
    # member closest to the wall), and the reward is the paper's eq. 18 of it.
    _, set_problem = robot_problem(1, use="set")
    reward = set_problem.stage_reward
    rng = np.random.default_rng(4)
    for near in (True, False):
        state = random_start(rng, near_wall=near)
        r_set = reward.state_values(state.center[None], state.mean_set.shape[None],
                                    state.cov[None], halfplane_distance)[0]
        means = np.vstack([state.mean_set.sample(20_000, rng),
                           [state.mean_set.support_point([0.0, -1.0, 0.0])]])
        worst = np.maximum(means[:, 1], 0.0).min()  # member distances to y <= 0
        dev = abs(state.center[2])
        d_eff = worst if worst >= 0.05 and dev <= np.deg2rad(20) else \
            1.0 + max(0.05 - worst, 0.0) + max(dev - np.deg2rad(20), 0.0)
        assert r_set == pytest.approx(-(d_eff**2 + 2e-3 * dev), rel=1e-9)


def test_bad_input_is_reported():
    sc, problem = robot_problem(2)
    with pytest.raises(ValueError, match="horizon"):
        robot_problem(0)
    from formulations.planning import PlanningProblem

    with pytest.raises(ValueError, match="inputs"):
        PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set, horizon=2,
                        stage_reward=problem.stage_reward, inputs=np.zeros((0, 1)))
    with pytest.raises(ValueError, match="lo <= hi"):
        PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set, horizon=2,
                        stage_reward=problem.stage_reward, input_bounds=([1.0], [0.0]))
    with pytest.raises(ValueError, match="distance"):
        DiscreteMaxMinPlanner(distance="nearest")

    def nan_distance(c, x, wall):
        return np.full(len(c), np.nan)

    with pytest.raises(PlanningError, match="not finite"):
        DiscreteMaxMinPlanner(distance=nan_distance).solve(problem, sc.initial_set)


def test_evaluate_defaults_to_the_exact_socp():
    # The default distance of PlanningProblem.evaluate is the cvxpy/Clarabel SOCP;
    # check it against the independent closed form on a half-plane wall.
    _, problem = robot_problem(3)
    rng = np.random.default_rng(9)
    for _ in range(3):
        state = random_start(rng)
        seq = problem.inputs[rng.integers(0, 5, 3)]
        assert problem.evaluate(state, seq) == pytest.approx(
            problem.evaluate(state, seq, distance=halfplane_distance), rel=1e-7, abs=1e-10)


def _scalar_problem(inputs, horizon=2):
    import casadi as ca

    from formulations import PlanningProblem, WorstMemberReward

    x, u, w, d = (ca.SX.sym(n) for n in "xuwd")
    model = sn.Model(x, u, w, d, x + ca.sqrt(u) + w + d)
    reward = WorstMemberReward(member_reward=lambda means, cov: -means[:, 0] ** 2, state_sup=0.0)
    return PlanningProblem(model=model, noise_cov=[[1e-4]], bias_set=sn.Ellipsoid([0.0], [[1e-4]]),
                           horizon=horizon, stage_reward=reward, inputs=inputs)


def test_prediction_failure_names_the_input_prefix():
    # sqrt(u) is NaN for u < 0: the failing branch is reported, not silently skipped.
    problem = _scalar_problem([0.25, -1.0])
    state = sn.GaussianSet(sn.Ellipsoid([-1.0], [[1e-2]]), [[1e-3]])
    with pytest.raises(PlanningError) as info:
        DiscreteMaxMinPlanner(distance="center", prune=False).solve(problem, state)
    assert info.value.prefix == (-1.0,)


def test_generic_worst_member_reward_equals_enumeration():
    problem = _scalar_problem([0.0, 0.04, 0.25, 1.0], horizon=3)
    state = sn.GaussianSet(sn.Ellipsoid([-1.5], [[0.04]]), [[1e-3]])
    plan = DiscreteMaxMinPlanner(distance="center").solve(problem, state)
    best, _ = brute_force(problem, state, None)
    assert plan.value == pytest.approx(best, rel=1e-12)
    # The worst member of x⁺ ∈ [c − r, c + r] under −x² is the end farther from 0.
    c, r = state.center[0], np.sqrt(state.mean_set.shape[0, 0])
    assert problem.stage_reward.state_values(
        state.center[None], state.mean_set.shape[None], state.cov[None], None)[0] == \
        pytest.approx(-max((c - r) ** 2, (c + r) ** 2))


def test_reward_needing_missing_coordinates_is_refused():
    import casadi as ca

    from formulations import HalfPlane, PlanningProblem, WallFollowingReward

    x, u, w, d = (ca.SX.sym(n) for n in "xuwd")
    model = sn.Model(x, u, w, d, x + u + w + d)
    with pytest.raises(ValueError, match="reads state coordinate 2"):
        PlanningProblem(model=model, noise_cov=[[1.0]], bias_set=sn.Ellipsoid([0.0], [[1.0]]),
                        horizon=1, inputs=[0.0],
                        stage_reward=WallFollowingReward(wall=HalfPlane([0.0, 1.0], 0.0),
                                                         safety_distance=0.05))
