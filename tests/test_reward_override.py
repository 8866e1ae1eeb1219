"""A planner scores the reward it was given: a subclass that overrides a numeric form and
inherits the symbolic one is scored numerically, on every path (issue 32, item 4)."""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest

from formulations import (
    ClearanceReward,
    HalfPlane,
    PlanningProblem,
    WallFollowingReward,
    symbolic_form,
    symbolic_mismatch,
)
from formulations.symbolic_rewards import NotSymbolic
from solvers.distance import distance_function
from solvers.planning import ContinuousPlanner, DiscreteMaxMinPlanner, MultiStagePlanner
from tests.planning_cases import WALL, random_start, robot_problem

AUTO = distance_function("auto")


class KeepTwentyCentimetres(WallFollowingReward):
    """The user's override from the issue: its own distance term, the parent's symbolic()
    (and the parent's bounds, which no longer hold for it)."""

    def from_distances(self, distances, centers, depths=None):
        return -((np.asarray(distances, dtype=float) - 0.2) ** 2) - 10.0 * (
            np.asarray(distances, dtype=float) < self.safety_distance)


class KeepTwentyDeclared(KeepTwentyCentimetres):
    """The same override with a bound of its own: the planner prunes with it."""

    @property
    def state_sup(self):
        return 0.0


class KeepTwentyRestated(KeepTwentyDeclared):
    """The same override with its symbolic form restated: the kernel may score it."""

    def symbolic(self, center, shape, cov, *, time=None):
        from formulations import symbolic_rewards as sym

        pos_c, pos_x = sym.measured_position(center, shape, cov, self.position_indices)
        d = sym.wall_distance(pos_c, pos_x, self.wall, time)
        return -((d - 0.2) ** 2) - 10.0 * ca.if_else(d < self.safety_distance, 1.0, 0.0)


class ShiftedClearance(ClearanceReward):
    def state_values(self, centers, shapes, covs, distance):
        return super().state_values(centers, shapes, covs, distance) - 1.0


def _override_problem(horizon, cls=KeepTwentyCentimetres):
    sc, base = robot_problem(horizon)
    reward = cls(wall=WALL, safety_distance=0.05, heading_index=None)
    return PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                           horizon=horizon, stage_reward=reward, inputs=sc.inputs,
                           input_bounds=base.input_bounds)


@pytest.fixture(scope="module")
def kernel_cache_dir(tmp_path_factory):
    path = tmp_path_factory.mktemp("kernels")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SETNMPC_CACHE_DIR", str(path))
        yield path


def test_the_mismatch_is_found_and_named():
    sym = (ca.SX.sym("c", 3), ca.SX.sym("X", 3, 3), ca.SX.sym("C", 3, 3))
    reward = KeepTwentyCentimetres(wall=WALL, safety_distance=0.05)
    reason = symbolic_mismatch(reward)
    assert "KeepTwentyCentimetres overrides from_distances()" in reason
    assert "inherits symbolic() from WallFollowingReward" in reason
    with pytest.raises(NotSymbolic, match="overrides from_distances"):
        symbolic_form(reward, *sym)
    assert symbolic_mismatch(KeepTwentyRestated(wall=WALL, safety_distance=0.05)) is None
    assert symbolic_mismatch(WallFollowingReward(wall=WALL, safety_distance=0.05)) is None
    shifted = ShiftedClearance(WALL, 0.05)
    assert "overrides state_values()" in symbolic_mismatch(shifted)
    # in a sum, the part is named
    with pytest.raises(NotSymbolic, match=r"part 1 of the sum \(ShiftedClearance\)"):
        symbolic_form(ClearanceReward(WALL, 0.05) + shifted, *sym)


def _enumerate(problem, state):
    values = {seq: problem.evaluate(state, problem.inputs[list(seq)], distance=AUTO)
              for seq in itertools.product(range(len(problem.inputs)), repeat=problem.horizon)}
    return max(values.values())


def test_inherited_bounds_are_dropped_for_the_override():
    # −s² bounds the wall-following reward, not the override: no bound, no pruning with it
    plain = WallFollowingReward(wall=WALL, safety_distance=0.05)
    override = KeepTwentyCentimetres(wall=WALL, safety_distance=0.05)
    assert plain.state_sup == -0.05**2 and override.state_sup == np.inf
    assert KeepTwentyDeclared(wall=WALL, safety_distance=0.05).state_sup == 0.0
    c, x = np.array([[0.0, 0.3, 0.0]]), np.eye(3)[None] * 1e-4
    assert override.state_bounds(c, x, x, AUTO, AUTO) is None
    assert plain.state_bounds(c, x, x, AUTO, AUTO) is not None
    shifted = ShiftedClearance(WALL, 0.05)
    assert shifted.state_sup == np.inf and shifted.state_bounds(c, x, x, AUTO, AUTO) is None
    assert ClearanceReward(WALL, 0.05).state_sup == 0.0


@pytest.mark.parametrize("cls", [KeepTwentyCentimetres, KeepTwentyDeclared])
@pytest.mark.parametrize("horizon", [1, 2, 3])
def test_the_override_is_scored_on_every_path(cls, horizon, kernel_cache_dir):
    problem = _override_problem(horizon, cls)
    rng = np.random.default_rng(10 + horizon)
    for state in (random_start(rng, near_wall=True), random_start(rng, near_wall=False)):
        best = _enumerate(problem, state)
        for kernel in ("compiled", "interpreted", "batched"):
            plan = DiscreteMaxMinPlanner(kernel=kernel).solve(problem, state)
            assert plan.value == pytest.approx(problem.evaluate(state, plan.inputs,
                                                                distance=AUTO), rel=1e-9)
            assert plan.value == pytest.approx(best, rel=1e-9)
            if kernel != "batched":
                assert plan.stats["path"] == f"{kernel}+batched"
                assert "overrides from_distances" in plan.stats["fallback_reason"]
        socp = DiscreteMaxMinPlanner(distance="socp", distance_bounds=True).solve(problem,
                                                                                 state)
        assert socp.value == pytest.approx(best, rel=1e-7)
        multi = MultiStagePlanner(branches=problem.bias_set.center[None]).solve(problem, state)
        assert multi.value == pytest.approx(
            DiscreteMaxMinPlanner(kernel="batched").solve(
                _point_bias(problem), state).value, rel=1e-9)


def _point_bias(problem):
    from dataclasses import replace

    import setnmpc as sn
    return replace(problem, bias_set=sn.Ellipsoid.point(problem.bias_set.center))


def test_a_restated_symbolic_form_is_compiled_and_agrees(kernel_cache_dir):
    problem = _override_problem(2, KeepTwentyRestated)
    state = random_start(np.random.default_rng(3), near_wall=True)
    plan = DiscreteMaxMinPlanner(kernel="interpreted").solve(problem, state)
    assert plan.stats["path"] == "interpreted"
    assert plan.value == pytest.approx(_enumerate(problem, state), rel=1e-9)


def test_the_continuous_planner_returns_the_true_value_of_an_override():
    problem = _override_problem(2)
    state = random_start(np.random.default_rng(4), near_wall=True)
    plan = ContinuousPlanner(max_relinearizations=2).solve(problem, state)
    assert plan.value == pytest.approx(problem.evaluate(state, plan.inputs, distance=AUTO),
                                       rel=1e-9)
    assert plan.value >= DiscreteMaxMinPlanner().solve(problem, state).value - 1e-9


def test_a_user_reward_that_restates_nothing_keeps_its_reason():
    class Own(ClearanceReward):
        def symbolic(self, center, shape, cov, *, time=None):
            raise NotSymbolic("Own has no symbolic form")

    sym = (ca.SX.sym("c", 3), ca.SX.sym("X", 3, 3), ca.SX.sym("C", 3, 3))
    assert symbolic_mismatch(Own(HalfPlane([0.0, 1.0], 0.0), 0.05)) is None
    with pytest.raises(NotSymbolic, match="Own has no symbolic form"):
        symbolic_form(Own(HalfPlane([0.0, 1.0], 0.0), 0.05), *sym)
