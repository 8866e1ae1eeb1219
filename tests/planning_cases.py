"""Shared fixtures of the planning tests: the walking robot along the wall y = 0."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import setnmpc as sn
from formulations import HalfPlane
from formulations.planning import PlanningProblem
from formulations.rewards import WallFollowingReward
from formulations.scenarios import paper_scenario

WALL = HalfPlane([0.0, 1.0], 0.0)  # the wall occupies y <= 0


def halfplane_distance(centers, shapes, wall):
    """Independent closed form for the wall y <= 0: max(0, c_y − √X_yy)."""
    return np.maximum(centers[:, 1] - np.sqrt(np.clip(shapes[:, 1, 1], 0, None)), 0.0)


def robot_problem(horizon=3, penalty="graded", use="set", kappa=0.0, heading_cap=20.0,
                  measurements=(), wall=WALL):
    sc = paper_scenario()
    reward = WallFollowingReward(wall=wall, safety_distance=0.05, alpha=2e-3, penalty=penalty,
                                 heading_cap=None if heading_cap is None else
                                 np.deg2rad(heading_cap), use=use, kappa=kappa)
    return sc, PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                               horizon=horizon, stage_reward=reward, inputs=sc.inputs,
                               input_bounds=(np.array([-np.deg2rad(4)]),
                                             np.array([np.deg2rad(4)])),
                               measurements=tuple(measurements))


def random_start(rng, near_wall=True):
    """A starting set near the wall, heading anywhere within ±15°."""
    y = rng.uniform(0.04, 0.09) if near_wall else rng.uniform(0.1, 0.3)
    c = np.array([rng.uniform(0, 2), y, np.deg2rad(rng.uniform(-15, 15))])
    f = rng.standard_normal((3, 3)) * np.array([0.01, 0.01, 0.005])
    x = f @ f.T
    cov = np.diag([0.005, 0.005, 0.01]) ** 2
    return sn.GaussianSet(sn.Ellipsoid(c, x), cov)


def assert_planner_equals_enumeration(problem, state, kernel):
    """The tree planner (with :func:`halfplane_distance`) against every input sequence
    scored by ``problem.evaluate``: equal value and an optimal sequence (1e-12
    relative); the kernel asked for ran with the batched user distance. Returns the plan."""
    from solvers import DiscreteMaxMinPlanner

    values = {seq: problem.evaluate(state, problem.inputs[list(seq)], distance=halfplane_distance)
              for seq in itertools.product(range(len(problem.inputs)), repeat=problem.horizon)}
    best = max(values.values())
    plan = DiscreteMaxMinPlanner(distance=halfplane_distance, kernel=kernel).solve(problem, state)
    assert plan.value == pytest.approx(best, rel=1e-12, abs=1e-15)
    assert values[tuple(plan.indices)] == pytest.approx(best, rel=1e-12, abs=1e-15)
    assert plan.stats["path"] == f"{kernel}+batched"
    return plan
