"""The per-node bounds from declared approach rates (formulations.reach) are admissible.

- on random states near the wall, every later set's reward is at most the bound
  ``state_sup_after`` computed from an earlier set of the same trajectory (every
  step of the full N = 4 tree checked against the declared rates first);
- the planner with the bounds equals enumeration of every sequence (N = 1-5,
  compiled and interpreted kernels, with and without an incumbent forcing cuts),
  and evaluates no more nodes than without them;
- a declaration the sets break raises ``RewardBoundError``; bad declarations get
  typed errors; the default (no declaration) is the constant bound.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from formulations.reach import WallApproach, signed_distances
from formulations.rewards import RewardBoundError, WallFollowingReward
from formulations.scenarios import paper_scenario
from setnmpc.errors import InvalidInputError, InvalidTypeError
from solvers import DiscreteMaxMinPlanner
from tests.planning_cases import WALL, halfplane_distance, random_start, robot_problem

SPREAD = 0.005  # declared growth of the half-width per step in these tests (metres)


def approach_problem(horizon, spread=SPREAD, **kw):
    sc, problem = robot_problem(horizon, **kw)
    declared = replace(sc.approach(), spread=spread)
    return sc, replace(problem, stage_reward=replace(problem.stage_reward, approach=declared))


def trajectories(problem, state):
    sets = {}
    for seq in itertools.product(range(len(problem.inputs)), repeat=problem.horizon):
        sets[seq] = problem.predict_sequence(state, problem.inputs[list(seq)])
    return sets


def rows(reward, sets):
    c = np.stack([s.center for s in sets])
    x = np.stack([s.mean_set.shape for s in sets])
    v = np.stack([s.cov for s in sets])
    return reward.approach_state(c, x, v), reward.state_values(c, x, v, halfplane_distance)


@pytest.mark.parametrize("seed", range(6))
def test_later_rewards_never_exceed_the_bound(seed):
    rng = np.random.default_rng(1000 + seed)
    _, problem = approach_problem(4, heading_cap=20.0 if seed % 2 else None)
    reward = problem.stage_reward
    state = problem.planning_set(random_start(rng))
    for sets in trajectories(problem, state).values():
        state_rows, values = rows(reward, sets)
        reward.check_approach(state_rows[:-1], state_rows[1:])  # the rates hold
        for t in range(len(sets) - 1):
            bound = reward.state_sup_after(state_rows[t:t + 1], len(sets) - 1 - t)[0]
            assert np.all(values[t + 1:] <= bound)
            assert np.all(bound <= reward.state_sup)


@pytest.mark.parametrize("kernel", ["compiled", "interpreted"])
@pytest.mark.parametrize("horizon", [1, 2, 3, 4, 5])
def test_planner_with_the_bounds_equals_enumeration(horizon, kernel):
    rng = np.random.default_rng(77 + horizon)
    _, problem = approach_problem(horizon)
    _, plain = robot_problem(horizon)
    for _trial in range(2 if horizon < 5 else 1):
        state = random_start(rng)
        values = {seq: problem.evaluate(state, problem.inputs[list(seq)],
                                        distance=halfplane_distance)
                  for seq in itertools.product(range(len(problem.inputs)), repeat=horizon)}
        best = max(values.values())
        # a poor incumbent (every input the first) forces cuts in trees of any size
        for warm in (None, np.zeros(horizon, dtype=int)):
            planner = DiscreteMaxMinPlanner(distance=halfplane_distance, kernel=kernel)
            plan = planner.solve(problem, state, warm_start=warm)
            assert plan.value == pytest.approx(best, rel=1e-12, abs=1e-15)
            assert values[tuple(plan.indices)] == pytest.approx(best, rel=1e-12, abs=1e-15)
            assert plan.stats["path"] == f"{kernel}+batched"
            base = DiscreteMaxMinPlanner(distance=halfplane_distance, kernel=kernel).solve(
                plain, state, warm_start=warm)
            assert tuple(base.indices) == tuple(plan.indices)
            assert plan.stats["nodes_evaluated"] <= base.stats["nodes_evaluated"]


def test_the_kernel_scored_path_cuts_the_hard_state_and_keeps_its_plan():
    from pathlib import Path

    from tests.scripts import load_script

    bench = load_script(Path(__file__).resolve().parents[1] / "benchmarks" /
                        "bench_hard_states.py", "bench_hard_states")
    sc = paper_scenario()
    state = bench.states()["edge-towards"]
    problem = sc.problem(horizon=5)
    declared = replace(problem, stage_reward=replace(problem.stage_reward,
                                                     approach=sc.approach()))
    before = DiscreteMaxMinPlanner(kernel="interpreted").solve(problem, state)
    after = DiscreteMaxMinPlanner(kernel="interpreted").solve(declared, state)
    assert after.stats["path"] == "interpreted"
    assert tuple(after.indices) == tuple(before.indices) and after.value == before.value
    assert after.stats["nodes_evaluated"] <= 0.3 * before.stats["nodes_evaluated"]


def test_a_broken_declaration_raises():
    _, problem = approach_problem(5, spread=0.0)
    state = random_start(np.random.default_rng(5))
    with pytest.raises(RewardBoundError, match="approached the wall"):
        DiscreteMaxMinPlanner(distance=halfplane_distance).solve(
            problem, state, warm_start=np.zeros(5, dtype=int))


def test_declarations_are_checked_and_default_to_none():
    with pytest.raises(InvalidInputError):
        WallApproach(speed=-1.0, spread=0.0)
    with pytest.raises(InvalidTypeError):
        WallFollowingReward(wall=WALL, safety_distance=0.05, approach=0.01)
    reward = WallFollowingReward(wall=WALL, safety_distance=0.05)
    assert reward.approach is None and "approach" not in repr(reward)
    c, x = np.array([[0.0, 0.08, 0.1]]), np.diag([1e-4, 1e-4, 1e-3])[None]
    assert reward.approach_state(c, x, x) is None
    assert np.all(reward.state_sup_after(np.zeros((1, 2)), 3) == -0.05**2)
    # the signed distance is the exact distance where apart, minus the depth where not
    got = signed_distances(c[:, :2], x[:, :2, :2], WALL)
    assert got == pytest.approx(0.08 - 0.01)


@pytest.mark.parametrize("approach", [False, True])
def test_reusing_the_dives_complete_levels_changes_no_bit(approach, monkeypatch):
    import solvers.planning._discrete as disc

    sc = paper_scenario()
    problem = sc.problem(horizon=5)
    if approach:
        problem = replace(problem, stage_reward=replace(problem.stage_reward,
                                                        approach=sc.approach()))
    state = random_start(np.random.default_rng(3))
    reused = DiscreteMaxMinPlanner(kernel="interpreted").solve(problem, state)
    dive = disc.DiscreteMaxMinPlanner._greedy
    monkeypatch.setattr(disc.DiscreteMaxMinPlanner, "_greedy",
                        lambda self, *a: (*dive(self, *a)[:3], []))
    fresh = DiscreteMaxMinPlanner(kernel="interpreted").solve(problem, state)
    assert reused.stats["nodes_reused"] == 155 and fresh.stats["nodes_reused"] == 0
    assert reused.value == fresh.value and tuple(reused.indices) == tuple(fresh.indices)
    for a, b in zip(reused.predicted, fresh.predicted, strict=True):
        assert np.array_equal(a.center, b.center)
        assert np.array_equal(a.mean_set.shape, b.mean_set.shape)
    assert reused.stats["nodes_evaluated"] == fresh.stats["nodes_evaluated"]
