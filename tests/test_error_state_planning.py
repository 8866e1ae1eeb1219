"""Planning over the filter's error states (formulations.error_states).

- the tree planner equals enumeration of every sequence (N = 1-4, compiled and
  interpreted kernels) on problems whose bias is a ``Constant`` or a ``Drift``;
- Monte Carlo: noise-free trajectories of members of the start set, with the constant
  held (or the drift moving by at most its rate) and integrated by the independent
  numpy dynamics of ``tests/oracle_planner.py``, stay inside the predicted mean sets;
- a constant is carried, not re-drawn: a learned (narrow) constant predicts a
  narrower set at the horizon than the paper's planner re-drawing the prior bound;
- the bound of a structured start is near-exact along the wall normal pulled back
  over the horizon (checked against the exact support);
- bad input gets typed errors naming the argument.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

import setnmpc as sn
from formulations.error_states import ErrorStates
from formulations.scenarios import paper_scenario
from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError
from solvers import DiscreteMaxMinPlanner
from solvers.experiments import ClosedLoopSettings, simulate
from tests.oracle_planner import dynamics
from tests.planning_cases import (
    assert_planner_equals_enumeration,
    robot_problem,
)

B = 0.2 * np.pi / 180.0  # the paper's steering-bias bound d_max


def constant_problem(horizon: int, half: float = B, **changes):
    sc, problem = robot_problem(horizon)
    return sc, replace(problem, bias_set=sn.Constant(sn.Box([0.0], [half])), **changes)


def drift_problem(horizon: int, rate: float, **changes):
    sc, problem = robot_problem(horizon)
    return sc, replace(problem, bias_set=sn.Drift(sn.Box([0.0], [B]), [rate]), **changes)


def start_set(rng, half: float = B, dim: int = 4):
    """A structured set over z = (x, y, φ, e…) near the wall: the constant correlated
    with the state through one generator, its own generator, an ellipsoidal term."""
    c = np.zeros(dim)
    c[:3] = [rng.uniform(0, 2), rng.uniform(0.06, 0.09), np.deg2rad(rng.uniform(-6, 6))]
    shared = np.zeros(dim)
    shared[:3] = rng.uniform(-1, 1, 3) * [0.002, 0.002, 0.004]
    shared[3] = 0.4 * half
    own = np.zeros(dim)
    own[3] = 0.6 * half
    term = np.zeros((dim, 3))
    term[:3, :3] = np.diag([0.004, 0.004, 0.006]) @ rng.normal(size=(3, 3)) / 2.0
    cov = np.zeros((dim, dim))
    cov[:3, :3] = np.diag([0.005, 0.005, 0.01]) ** 2
    gens = np.column_stack([shared, own])
    return sn.GaussianSet(sn.Ellipsotope(c, gens, [term]), cov), (c, gens, term)


def sample_members(parts, rng, count):
    """Members c + G ξ + L v with ξ in the box (corners included) and ‖v‖ ≤ 1."""
    c, gens, term = parts
    xi = rng.uniform(-1, 1, (count, gens.shape[1]))
    xi[: count // 4] = np.sign(xi[: count // 4])
    v = rng.normal(size=(count, term.shape[1]))
    v *= (rng.uniform(0, 1, (count, 1)) ** (1 / term.shape[1])) / np.linalg.norm(v, axis=1,
                                                                                   keepdims=True)
    v[: count // 2] /= np.linalg.norm(v[: count // 2], axis=1, keepdims=True)
    return c + xi @ gens.T + v @ term.T


def inside(points, ellipsoid_set, tol=1e-6):
    """Normalized distances (p − c)ᵀ X⁺ (p − c) ≤ 1 + tol for every point."""
    c, x = ellipsoid_set.center, ellipsoid_set.mean_set.shape
    diff = points - c
    q = np.einsum("ij,jk,ik->i", diff, np.linalg.pinv(x, rcond=1e-12), diff)
    return np.all(q <= 1.0 + tol), float(q.max())


@pytest.mark.parametrize("horizon", [1, 2, 3, 4])
@pytest.mark.parametrize("kernel", ["compiled", "interpreted"])
@pytest.mark.parametrize("kind", ["constant", "drift"])
def test_planner_over_error_states_equals_enumeration(horizon, kernel, kind):
    _, problem = (constant_problem(horizon) if kind == "constant"
                  else drift_problem(horizon, 4 * B / 240))
    assert problem.error_states is not None and problem.model.nx == 4
    state, _ = start_set(np.random.default_rng(300 + horizon))
    plan = assert_planner_equals_enumeration(problem, state, kernel)
    assert all(s.dim == 4 for s in plan.predicted)


@pytest.mark.parametrize("kernel", ["compiled", "interpreted"])
def test_symbolic_rewards_over_error_states_run_the_kernel_asked_for(kernel):
    _, problem = constant_problem(3)
    state, _ = start_set(np.random.default_rng(7))
    plan = DiscreteMaxMinPlanner(kernel=kernel).solve(problem, state)
    assert plan.stats["path"] == kernel
    best = max(problem.evaluate(state, problem.inputs[list(seq)])
               for seq in itertools.product(range(len(problem.inputs)), repeat=3))
    assert plan.value == pytest.approx(best, rel=1e-12, abs=1e-15)


def assert_trajectories_inside(problem, rng, error_step):
    """Members of a random start set, integrated by the oracle's dynamics with the error
    coordinate moved by ``error_step(count)`` each step, stay in the predicted sets."""
    state, parts = start_set(rng)
    inputs = problem.inputs[rng.integers(0, len(problem.inputs), problem.horizon)]
    sets = problem.predict_sequence(state, inputs)
    z = sample_members(parts, rng, 4000)
    for k, pred in enumerate(sets):
        ok, worst = inside(z, pred)
        assert ok, f"step {k}: a member outside the predicted set ({worst:.6f})"
        if k < len(inputs):
            u = float(inputs[k][0])
            z = np.array([np.append(dynamics(m, u, 0.01)[0], m[3] + s)
                          for m, s in zip(z, error_step(len(z)), strict=True)])


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_predicted_sets_contain_trajectories_with_the_constant_held(seed):
    _, problem = constant_problem(5, inflate=True)
    assert_trajectories_inside(problem, np.random.default_rng(seed), np.zeros)


def test_predicted_sets_contain_trajectories_with_the_drift_moving():
    rng = np.random.default_rng(21)
    rate = 4 * B / 240
    _, problem = drift_problem(5, rate, inflate=True)
    assert_trajectories_inside(problem, rng, lambda count: rng.choice([-rate, rate], count)
                               * (rng.uniform(size=count) < 0.8))


def test_a_learned_constant_is_carried_not_redrawn_at_its_prior():
    rng = np.random.default_rng(31)
    horizon = 8
    _, paper = robot_problem(horizon)
    _, carried = constant_problem(horizon)
    state, _ = start_set(rng, half=B / 10)  # a constant learned to a tenth of its bound
    x_part = sn.GaussianSet(sn.Ellipsoid(state.center[:3],
                                         carried.planning_set(state).mean_set.shape[:3, :3]),
                            state.cov[:3, :3])
    inputs = np.zeros(horizon)
    wide = paper.predict_sequence(x_part, inputs)[-1].mean_set.shape
    narrow = carried.predict_sequence(state, inputs)[-1].mean_set.shape
    assert np.sqrt(narrow[2, 2]) < 0.6 * np.sqrt(wide[2, 2])  # heading
    assert np.sqrt(narrow[1, 1]) < np.sqrt(wide[1, 1])  # distance to the wall
    # the constant's own width is its start width, up to the fit's inflation
    start_e = carried.planning_set(state).mean_set.shape[3, 3]
    assert carried.predict_sequence(state, inputs)[-1].mean_set.shape[3, 3] == pytest.approx(
        start_e, rel=1e-9)


def pulled_back_normals(center, horizon, step_size=0.01):
    """The wall normal (0, 1, 0, 0) pulled back to z_0 along the centre's trajectory under
    the middle input (0) with the oracle's own Jacobians, then the constant's axis."""
    z, jac, rows = np.asarray(center, dtype=float), np.eye(4), [np.array([0.0, 1.0, 0, 0])]
    for _ in range(horizon):
        value, a = dynamics(z, 0.0, step_size)
        step = np.vstack([a, [0.0, 0.0, 0.0, 1.0]])  # the constant's row: e⁺ = e
        jac, z = step @ jac, np.append(value, z[3])
        rows.append(rows[0] @ jac)
    return np.array([*rows, [0.0, 0.0, 0.0, 1.0]])


def test_the_bound_of_a_structured_start_is_near_exact_along_the_horizon():
    rng = np.random.default_rng(41)
    _, problem = constant_problem(5)
    for _ in range(10):
        state, _ = start_set(rng)
        exact = state.mean_set
        bound = problem.planning_set(state)
        dirs = pulled_back_normals(state.center, problem.horizon)
        for i, ell in enumerate(-dirs):  # towards the wall, then the constant's axis
            h_exact = exact.support(ell) - ell @ exact.center
            h_bound = np.sqrt(ell @ bound.mean_set.shape @ ell)
            assert h_exact - 1e-12 <= h_bound <= (1.3 if i <= 5 else 3.0) * h_exact, i
        # containment in 300 random directions
        rand = rng.normal(size=(300, 4))
        assert np.all(bound.mean_set.support(rand) >= exact.support(rand) - 1e-12)


def test_bad_input_over_error_states_gets_typed_errors():
    _, problem = robot_problem(2)
    with pytest.raises(InvalidTypeError, match="bias_set") as err:
        replace(problem, bias_set="constant")
    assert err.value.argument == "bias_set"
    with pytest.raises((InvalidInputError, DimensionError)) as err:
        replace(problem, bias_set=sn.Constant(sn.Box([0.0, 0.0], [B, B])))
    assert err.value.argument == "bias_set"
    _, carried = constant_problem(2)
    x_only = sn.GaussianSet(sn.Ellipsoid([0.0, 0.1, 0.0], 1e-4 * np.eye(3)), 1e-6 * np.eye(3))
    with pytest.raises(InvalidTypeError, match="augmented_state") as err:
        DiscreteMaxMinPlanner().solve(carried, x_only)
    assert err.value.argument == "state_set"
    assert isinstance(carried.error_states, ErrorStates)
    with pytest.raises(DimensionError, match="augmented_state") as err:
        carried.error_states.planning_state(x_only)
    assert err.value.argument == "augmented"
    with pytest.raises(InvalidTypeError, match="GaussianSet"):
        carried.error_states.planning_state(np.zeros(4))
    with pytest.raises(InvalidInputError, match="already plans over error states"):
        replace(carried, bias_set=sn.Constant(sn.Box([0.0], [B])))
    with pytest.raises(InvalidInputError, match="error_states") as err:
        replace(problem, error_states=carried.error_states)
    assert err.value.argument == "error_states"
    with pytest.raises(InvalidInputError, match="plan_error_states"):
        ClosedLoopSettings(plan_error_states="yes")  # type: ignore[arg-type]


def test_error_models_of_per_step_errors_plan_as_the_paper():
    sc, problem = robot_problem(3)
    same = replace(problem, bias_set=sn.PerStep(sc.bias_set))
    assert same.error_states is None and same.model is problem.model
    state = sn.GaussianSet(sn.Ellipsoid([0.5, 0.08, 0.0], 1e-5 * np.eye(3)), 1e-6 * np.eye(3))
    a = DiscreteMaxMinPlanner().solve(problem, state)
    b = DiscreteMaxMinPlanner().solve(same, state)
    assert a.value == b.value and list(a.indices) == list(b.indices)


def test_the_closed_loop_plans_over_the_learned_constant():
    sc = paper_scenario(bias_model="constant", bias_profile="toward-wall")
    settings = ClosedLoopSettings(steps=6, plan_error_states=True)
    log = simulate(sc, "sets-of-densities", 3, settings)
    assert len(log.inputs) == 6
    assert all(s.dim == 3 for sets in log.planned_sets for s in sets)  # logged over x
    off = simulate(sc, "sets-of-densities", 3, replace(settings, plan_error_states=False))
    assert len(off.inputs) == 6


def test_the_continuous_planner_plans_over_error_states():
    from solvers import ContinuousPlanner

    _, problem = constant_problem(3)
    state, _ = start_set(np.random.default_rng(1))
    plan = ContinuousPlanner().solve(problem, state)
    inputs = np.asarray(plan.inputs).reshape(3, 1)
    lo, hi = problem.input_bounds
    assert np.all(inputs >= lo - 1e-9) and np.all(inputs <= hi + 1e-9)
    assert plan.value == pytest.approx(problem.evaluate(state, inputs), rel=1e-6, abs=1e-9)
    grid = DiscreteMaxMinPlanner().solve(problem, state)
    assert plan.value >= grid.value - 1e-9  # the grid's sequences are inside the box


def test_a_drift_wider_than_its_box_is_planned_from_its_box_and_stays_sound():
    rng = np.random.default_rng(51)
    _, problem = drift_problem(3, 4 * B / 240)
    state, parts = start_set(rng, half=3 * B)  # the carried drift set: 3x its box
    planned = problem.error_states.planning_state(state)
    assert planned.mean_set.half_widths()[3] == pytest.approx(B, rel=1e-12)
    z = sample_members(parts, rng, 5000)
    kept = z[np.abs(z[:, 3]) <= B]  # the members the truth can be: inside the box
    assert len(kept) > 500
    dirs = rng.normal(size=(400, 4))
    assert np.all(kept @ dirs.T <= planned.mean_set.support(dirs)[None] + 1e-12)
    # the x part is exactly the carried one
    for ell in np.eye(4)[:3]:
        assert planned.mean_set.support(ell) == pytest.approx(state.mean_set.support(ell),
                                                              rel=1e-12)
    narrow, _ = start_set(rng)  # within its box: kept as carried, correlation and all
    assert problem.error_states.planning_state(narrow) is narrow or np.allclose(
        problem.error_states.planning_state(narrow).mean_set.support(dirs),
        narrow.mean_set.support(dirs))


def _learned_filter(steps: int = 140):
    """adversarial's filter, the bias learned, after ``steps`` of the reference path."""
    from formulations.scenarios.reference_path import reference_path

    sc = paper_scenario(bias_profile="toward-wall", bias_model="constant", learn_constants=True)
    filt = sc.set_filter(gain="kalman")
    path = reference_path(sc, steps, seed=3)
    for k in range(steps):
        filt.predict([path.inputs[k]])
        if (k + 1) % sc.parameters.measurement_period == 0:
            filt.update(path.ranges[k], "ranges")
    return sc, filt


@pytest.mark.parametrize("horizon", [1, 2, 3])
@pytest.mark.parametrize("kernel", ["compiled", "interpreted"])
def test_planner_from_a_learned_filter_equals_enumeration(horizon, kernel):
    sc, filt = _learned_filter()
    assert filt.constant_set(0).half_widths()[0] < sc.parameters.bias_bound  # learned
    _, problem = robot_problem(horizon)
    problem = replace(problem, bias_set=filt.errors)
    state = problem.error_states.planning_state(filt.augmented_state)
    assert state.is_structured and state.dim == 4
    assert_planner_equals_enumeration(problem, state, kernel)
