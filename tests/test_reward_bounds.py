"""Branch and bound with the rewards' declared bounds, against brute-force enumeration.

The enumeration predicts every sequence of ``U^N`` level by level with the public
``PlanningProblem.predict_step`` (no pruning, no kernel) and scores the sets with
the independent half-plane closed form; the planner runs the compiled or the
interpreted kernel with its own symbolic distance.
"""

import numpy as np
import pytest

from formulations.rewards import RewardBoundError, SetReward, WallFollowingReward
from solvers import DiscreteMaxMinPlanner
from tests.planning_cases import halfplane_distance, random_start, robot_problem


def enumerate_all(problem, state):
    """Values of all ``K^N`` sequences, the first index varying slowest."""
    k, n = len(problem.inputs), problem.horizon
    c, x, cov = state.center[None], state.mean_set.shape[None], state.cov[None]
    acc = problem.stage_reward.state_values(c, x, cov, halfplane_distance)
    for step in range(1, n + 1):
        c, x, cov, acc = (np.repeat(a, k, axis=0) for a in (c, x, cov, acc))
        u = np.tile(problem.inputs, (len(c) // k, 1))
        c, x, cov = problem.predict_step(c, x, cov, u, step)
        reward = problem.terminal if step == n else problem.stage_reward
        acc = acc + reward.state_values(c, x, cov, halfplane_distance)
    return acc


@pytest.mark.parametrize("horizon", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("kernel", ["compiled", "interpreted"])
def test_pruned_search_equals_enumeration(horizon, kernel):
    _, problem = robot_problem(horizon)
    rng = np.random.default_rng(100 + horizon)
    for state in (random_start(rng, near_wall=True), random_start(rng, near_wall=False)):
        values = enumerate_all(problem, state)
        plan = DiscreteMaxMinPlanner(kernel=kernel).solve(problem, state)
        assert plan.stats["path"] == kernel
        assert plan.value == pytest.approx(values.max(), rel=1e-9, abs=1e-14)
        flat = int(np.ravel_multi_index(tuple(plan.indices), (len(problem.inputs),) * horizon))
        assert values[flat] == pytest.approx(values.max(), rel=1e-9, abs=1e-14)
        stats = plan.stats
        assert stats["nodes_evaluated"] + stats["nodes_skipped"] == stats["tree_size"]


def test_wall_following_rewards_never_exceed_their_declared_bound():
    """``r ≤ −s²`` on every set of an exhaustive enumeration (the bound the pruning uses)."""
    _, problem = robot_problem(3)
    reward = problem.stage_reward
    assert isinstance(reward, WallFollowingReward)
    rng = np.random.default_rng(4)
    for _ in range(3):
        state = random_start(rng, near_wall=True)
        k = len(problem.inputs)
        c, x, cov = state.center[None], state.mean_set.shape[None], state.cov[None]
        for step in range(1, 4):
            c, x, cov = (np.repeat(a, k, axis=0) for a in (c, x, cov))
            c, x, cov = problem.predict_step(c, x, cov, np.tile(problem.inputs,
                                                                (len(c) // k, 1)), step)
            assert np.max(reward.state_values(c, x, cov, halfplane_distance)) <= \
                -reward.safety_distance**2


class _Declared(SetReward):
    """``r = −(c_y − 0.1)²`` with a declared ``sup r`` (``inf``: no bound)."""

    def __init__(self, state_sup=np.inf, input_sup=np.inf, bonus=0.0):
        self.state_sup, self.input_sup, self.bonus = state_sup, input_sup, bonus

    def state_values(self, centers, shapes, covs, distance):
        return -(centers[:, 1] - 0.1) ** 2

    def input_values(self, inputs):
        return np.full(len(inputs), self.bonus)

    def __repr__(self):
        return f"_Declared({self.state_sup}, {self.input_sup}, {self.bonus})"


def _problem_with(reward, horizon=3):
    from formulations.planning import PlanningProblem

    sc, _ = robot_problem(horizon)
    return PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                           horizon=horizon, stage_reward=reward, inputs=sc.inputs)


def test_a_reward_without_a_bound_is_searched_exhaustively():
    problem = _problem_with(_Declared())
    state = random_start(np.random.default_rng(1))
    plan = DiscreteMaxMinPlanner(kernel="batched").solve(problem, state)
    # only leaves, which have no subtree, can be dropped: nothing is skipped
    assert plan.stats["nodes_skipped"] == 0
    assert plan.stats["nodes_evaluated"] == plan.stats["tree_size"]
    values = enumerate_all(problem, state)
    assert plan.value == pytest.approx(values.max(), rel=1e-12)


def test_a_valid_declared_bound_prunes_and_stays_exact():
    problem = _problem_with(_Declared(state_sup=0.0, input_sup=0.0), horizon=4)
    state = random_start(np.random.default_rng(2))
    plan = DiscreteMaxMinPlanner(kernel="batched").solve(problem, state)
    assert plan.stats["nodes_skipped"] > 0
    assert plan.value == pytest.approx(enumerate_all(problem, state).max(), rel=1e-12)


@pytest.mark.parametrize("kernel", ["batched", "interpreted"])
def test_a_violated_state_bound_is_a_typed_error_naming_the_reward(kernel):
    problem = _problem_with(_Declared(state_sup=-1.0))  # every value is above −1
    with pytest.raises(RewardBoundError) as err:
        DiscreteMaxMinPlanner(kernel=kernel).solve(problem,
                                                   random_start(np.random.default_rng(3)))
    assert err.value.reward == "_Declared"
    assert err.value.argument == "stage_reward"
    assert err.value.bound == -1.0 and err.value.value > -1.0
    assert "_Declared" in str(err.value) and isinstance(err.value, ValueError)


def test_a_violated_input_bound_is_a_typed_error():
    problem = _problem_with(_Declared(input_sup=0.0, bonus=0.5))
    with pytest.raises(RewardBoundError) as err:
        DiscreteMaxMinPlanner(kernel="batched").solve(problem,
                                                      random_start(np.random.default_rng(3)))
    assert err.value.value == 0.5 and err.value.bound == 0.0
