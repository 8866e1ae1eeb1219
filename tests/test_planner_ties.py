"""Plans do not hang on the last bit of a reward: a stated tolerance, a fixed order.

A linear model ``y⁺ = y + u`` whose only reward is terminal: every permutation of
the same inputs ends in the same set, so the optimal sequences tie exactly in exact
arithmetic and differ only by round-off in floating point (the sums run in another
order). Multiplying every reward by ``1 + 1e-12·ε`` (``ε`` uniform in [−1, 1]) must
not move the plan, which must be the first optimal sequence in the input set's
order; the oracle finds that sequence by integer arithmetic on the input indices.
"""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest

import setnmpc as sn
from formulations import HalfPlane
from formulations.planning import PlanningProblem
from formulations.rewards import SetReward, WallFollowingReward
from solvers import DiscreteMaxMinPlanner
from solvers.planning import MultiStagePlanner
from solvers.planning._ties import TIE_RTOL, first_best

STEP = 0.01
INPUTS = STEP * np.arange(-2, 3)  # U = {-0.02, -0.01, 0, 0.01, 0.02}, in this order
WALL = HalfPlane([0.0, 1.0], 0.0)
SAFETY = 0.05


class _Zero(SetReward):
    """A stage reward of zero: only the terminal set counts."""

    state_sup = 0.0

    def state_values(self, centers, shapes, covs, distance):
        return np.zeros(len(centers))


class _Perturbed(SetReward):
    """``reward · (1 + 1e-12 ε)``, a fresh ``ε`` for every set scored."""

    def __init__(self, reward, rng):
        self.reward, self.rng = reward, rng
        self.state_sup = reward.state_sup * (1 - 1e-12) if reward.state_sup < 0 else \
            reward.state_sup * (1 + 1e-12)

    def state_values(self, centers, shapes, covs, distance):
        values = self.reward.state_values(centers, shapes, covs, distance)
        return values * (1.0 + 1e-12 * self.rng.uniform(-1, 1, len(values)))


def _problem(terminal, horizon=3):
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 1)
    w, d = ca.SX.sym("w", 2), ca.SX.sym("d", 1)
    model = sn.Model(x, u, w, d, ca.vertcat(x[0] + 0.1, x[1] + u[0] + d[0]) + w)
    return PlanningProblem(model=model, noise_cov=1e-8 * np.eye(2),
                           bias_set=sn.Ellipsoid([0.0], [[1e-8]]), horizon=horizon,
                           stage_reward=_Zero(), terminal_reward=terminal, inputs=INPUTS)


def _start(y):
    return sn.GaussianSet(sn.Ellipsoid([0.0, y], np.diag([1e-4, 1e-4])), 1e-8 * np.eye(2))


def _oracle(horizon, start_y, width):
    """The first sequence (lexicographic in the indices) whose exact sum of inputs is best.

    The terminal set is ``y_N = y_0 + STEP·Σ(i − 2)``, the reward ``−d²`` above ``s``;
    the best reachable integer sum ``Σ(i − 2)`` puts the set's lowest point nearest ``s``
    from above.
    """
    sums = {}
    for seq in itertools.product(range(len(INPUTS)), repeat=horizon):
        sums.setdefault(sum(i - 2 for i in seq), seq)  # product() runs in lexicographic order
    feasible = [k for k in sums if start_y + STEP * k - width >= SAFETY - 1e-12]
    return np.array(sums[min(feasible)])


@pytest.mark.parametrize("kernel", ["interpreted", "batched"])
@pytest.mark.parametrize("start_y", [0.072, 0.083, 0.0945])
def test_a_perturbed_reward_leaves_the_plan_unchanged(kernel, start_y):
    reward = WallFollowingReward(wall=WALL, safety_distance=SAFETY, alpha=0.0, heading_index=None)
    state = _start(start_y)
    expected = _oracle(3, start_y, width=0.01)
    plans = [DiscreteMaxMinPlanner(kernel=kernel, warm_start=False).solve(
        _problem(_Perturbed(reward, np.random.default_rng(seed))), state)
        for seed in range(12)]
    plain = DiscreteMaxMinPlanner(kernel=kernel).solve(_problem(reward), state)
    for plan in [plain, *plans]:
        np.testing.assert_array_equal(plan.indices, expected)
    # many sequences tie: the band is not empty by accident
    assert sum(1 for s in itertools.product(range(5), repeat=3)
               if sum(s) == sum(expected)) >= 10


def test_the_multistage_planner_breaks_ties_the_same_way():
    reward = WallFollowingReward(wall=WALL, safety_distance=SAFETY, alpha=0.0, heading_index=None)
    state = _start(0.083)
    expected = _oracle(3, 0.083, width=0.01)
    for seed in range(8):
        plan = MultiStagePlanner(branches=[[0.0]]).solve(
            _problem(_Perturbed(reward, np.random.default_rng(seed))), state)
        assert plan.indices[0] == expected[0]


def test_first_best_is_argmax_with_a_stated_tolerance():
    v = np.array([[1.0, 1.0 + 0.5 * TIE_RTOL, 0.5], [-3.0, -2.0, -2.0 * (1 - 0.4 * TIE_RTOL)]])
    np.testing.assert_array_equal(first_best(v, axis=1), [0, 1])
    np.testing.assert_array_equal(first_best(np.array([0.0, 1.0, 1.0 + 3 * TIE_RTOL])), [2])
