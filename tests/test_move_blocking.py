"""Move blocking: the input of each decision held for its block of steps.

Every blocked plan is checked against brute-force enumeration of the blocked
decisions, each scored by ``PlanningProblem.evaluate`` of its full held sequence
with the independent half-plane closed form.
"""

import itertools
from pathlib import Path

import numpy as np
import pytest

from formulations.planning import PlanningProblem
from formulations.scenarios import paper_scenario
from setnmpc.errors import InvalidInputError, InvalidTypeError
from solvers import ContinuousPlanner, DiscreteMaxMinPlanner
from solvers.experiments import load_scenario
from solvers.planning import MultiStagePlanner
from tests.planning_cases import halfplane_distance, random_start, robot_problem

ROOT = Path(__file__).resolve().parents[1]


def blocked(problem, blocks):
    fields = {f: getattr(problem, f) for f in problem.__dataclass_fields__}
    return PlanningProblem(**{**fields, "horizon": sum(blocks), "blocks": blocks})


def brute_force(problem, state):
    """Best value over every decision sequence, each scored on its held sequence."""
    values = {}
    for seq in itertools.product(range(len(problem.inputs)),
                                 repeat=len(problem.block_lengths)):
        held = problem.held_sequence(problem.inputs[list(seq)])
        values[seq] = problem.evaluate(state, held, distance=halfplane_distance)
    return max(values.values()), values


@pytest.mark.parametrize("blocks", [(1, 2), (2, 1, 1), (3,), (1, 1, 3)])
@pytest.mark.parametrize("kernel", ["interpreted", "batched"])
def test_blocked_plan_equals_enumeration_and_evaluate(blocks, kernel):
    _, base = robot_problem(3)
    problem = blocked(base, blocks)
    rng = np.random.default_rng(sum(blocks) * 7 + len(blocks))
    for state in (random_start(rng, near_wall=True), random_start(rng, near_wall=False)):
        best, values = brute_force(problem, state)
        plan = DiscreteMaxMinPlanner(distance=halfplane_distance, kernel=kernel).solve(
            problem, state)
        assert plan.value == pytest.approx(best, rel=1e-12, abs=1e-15)
        assert plan.stats["levels"] == len(blocks)
        assert plan.stats["tree_size"] == sum(5**d for d in range(1, len(blocks) + 1))
        # the plan is a held sequence of N steps, and evaluate of it is the plan's value
        assert plan.indices.shape == (sum(blocks),)
        decisions = plan.indices[list(problem.block_starts)]
        np.testing.assert_array_equal(np.repeat(decisions, blocks), plan.indices)
        assert values[tuple(decisions)] == pytest.approx(plan.value, rel=1e-12, abs=1e-15)
        assert problem.evaluate(state, plan.inputs, distance=halfplane_distance) == \
            pytest.approx(plan.value, rel=1e-12, abs=1e-15)
        # the predicted sets are those of the held sequence, all N + 1 of them
        sets = problem.predict_sequence(state, plan.inputs)
        assert len(plan.predicted) == len(sets) == sum(blocks) + 1
        for got, want in zip(plan.predicted, sets, strict=True):
            np.testing.assert_allclose(got.center, want.center, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(got.mean_set.shape, want.mean_set.shape, rtol=1e-7,
                                       atol=1e-14)


def test_blocked_ten_step_horizon_compiled_matches_interpreted():
    sc = paper_scenario()
    problem = sc.problem(horizon=10, blocks=(1, 1, 2, 2, 4))
    assert problem.blocks == (1, 1, 2, 2, 4) and problem.horizon == 10
    state = random_start(np.random.default_rng(3))
    plans = [DiscreteMaxMinPlanner(kernel=k).solve(problem, state)
             for k in ("compiled", "interpreted")]
    assert plans[0].stats["path"] == "compiled"
    assert plans[0].value == pytest.approx(plans[1].value, rel=1e-10)
    np.testing.assert_array_equal(plans[0].indices, plans[1].indices)
    assert problem.evaluate(state, plans[0].inputs) == pytest.approx(plans[0].value,
                                                                     rel=1e-6)


def test_warm_start_shifts_the_held_sequence():
    _, base = robot_problem(3)
    problem = blocked(base, (1, 2))
    state = random_start(np.random.default_rng(11))
    planner = DiscreteMaxMinPlanner(distance=halfplane_distance, kernel="batched")
    first = planner.solve(problem, state)
    again = planner.solve(problem, state)  # warm-started from the shifted first plan
    assert again.value == pytest.approx(first.value, rel=1e-12)
    assert again.stats["incumbent_evaluations"] > 0
    # an explicit warm start is N per-step indices; a wrong length is refused
    with pytest.raises(InvalidInputError) as err:
        planner.solve(problem, state, warm_start=np.array([0, 1]))
    assert err.value.argument == "warm_start"


@pytest.mark.parametrize(("blocks", "error"), [
    ((1, 1), InvalidInputError),          # sums to 2, horizon 3
    ((1, 1, 2), InvalidInputError),       # sums to 4
    ((0, 3), InvalidInputError),          # a zero block
    ((4, -1), InvalidInputError),         # a negative block
    ((), InvalidInputError),              # no block
    ((1.0, 2.0), InvalidTypeError),       # not integers
    ("12", InvalidTypeError),             # not a sequence of integers
    (3, InvalidTypeError),
])
def test_bad_blocks_are_typed_errors_naming_the_argument(blocks, error):
    _, base = robot_problem(3)
    fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
    with pytest.raises(error) as err:
        PlanningProblem(**{**fields, "blocks": blocks})
    assert err.value.argument == "blocks"
    with pytest.raises(error):
        paper_scenario(horizon=3, blocks=blocks)


def test_scenario_problem_passes_blocks_through():
    sc = paper_scenario(horizon=10, blocks=(1, 1, 2, 2, 4))
    assert sc.problem().blocks == (1, 1, 2, 2, 4)
    assert sc.problem(horizon=4).blocks is None  # another horizon: no default blocking
    assert sc.problem(horizon=6, blocks=(3, 3)).block_starts == (0, 3)
    with pytest.raises(InvalidInputError):
        sc.problem(horizon=6, blocks=(1, 1, 2, 2, 4))


@pytest.mark.parametrize("name", ["long-blocked10", "paper-blocked10"])
def test_scenario_files_of_the_blocked_campaigns(name):
    spec = load_scenario(ROOT / "docs" / "scenarios" / f"{name}.toml")
    assert spec.parameters["horizon"] == 10
    assert spec.parameters["blocks"] == (1, 1, 2, 2, 4)


def test_held_sequence_checks_its_shape():
    problem = paper_scenario().problem(horizon=5, blocks=(2, 3))
    np.testing.assert_array_equal(problem.held_sequence([1.0, 2.0])[:, 0],
                                  [1.0, 1.0, 2.0, 2.0, 2.0])
    with pytest.raises(InvalidInputError) as err:
        problem.held_sequence([1.0, 2.0, 3.0])
    assert err.value.argument == "decisions"


def test_continuous_planner_takes_the_same_blocking():
    sc = paper_scenario()
    problem = sc.problem(horizon=6, blocks=(1, 2, 3))
    state = random_start(np.random.default_rng(5))
    plan = ContinuousPlanner().solve(problem, state)
    u = np.asarray(plan.inputs)
    np.testing.assert_array_equal(u[1:3], np.repeat(u[1], 2))
    np.testing.assert_array_equal(u[3:], np.repeat(u[3], 3))
    assert problem.evaluate(state, u) == pytest.approx(plan.value, rel=1e-9)
    # never worse than its discrete blocked warm start
    discrete = DiscreteMaxMinPlanner().solve(problem, state)
    assert plan.value >= discrete.value - 1e-12
    # a warm start that is not held is held from each block's first step
    start = np.deg2rad([1.0, 2.0, -1.0, 0.0, 3.0, 3.0])
    plan = ContinuousPlanner(relinearize=False, max_iterations=1).solve(problem, state,
                                                                         warm_start=start)
    assert plan.stats["warm_start_value"] == pytest.approx(
        problem.evaluate(state, problem.held_sequence(start[[0, 1, 3]])), rel=1e-12)


def test_multistage_planner_refuses_blocking():
    problem = paper_scenario().problem(horizon=4, blocks=(2, 2))
    with pytest.raises(InvalidInputError) as err:
        MultiStagePlanner().solve(problem, random_start(np.random.default_rng(0)))
    assert err.value.argument == "problem"


def test_a_campaign_runs_blocked_from_its_scenario_file(tmp_path):
    import json

    from solvers.experiments.cli import main

    out = tmp_path / "blocked"
    assert main(["compare", "--scenario", str(ROOT / "docs" / "scenarios" /
                                              "paper-blocked10.toml"),
                 "--runs", "1", "--steps", "4", "--controller", "sets-of-densities",
                 "--out", str(out)]) == 0
    spec = json.loads((out / "campaign.json").read_text(encoding="utf-8"))
    assert spec["parameters"]["horizon"] == 10
    assert spec["parameters"]["blocks"] == [1, 1, 2, 2, 4]
    assert (out / "runs.csv").read_text(encoding="utf-8").count("\n") == 2
