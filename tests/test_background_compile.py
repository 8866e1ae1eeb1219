"""No plan waits on the compiler: a build that outlasts its wait runs in the background,
the plans run interpreted meanwhile (saying why), the user is told once, and the compiled
kernel is swapped in when it is ready (issue 32, item 5). No wall-clock time is asserted:
the wait is set to zero so that every build goes to the background."""

from __future__ import annotations

import warnings

import casadi as ca
import numpy as np
import pytest

import setnmpc as sn
from formulations import GoalReward, PlanningProblem
from setnmpc.cache import BackgroundCompileWarning
from solvers.planning import DiscreteMaxMinPlanner
from solvers.planning import _kernel_cache as kernel_cache


def _point_robot() -> PlanningProblem:
    """A model of its own (a kernel cache entry of its own): x⁺ = x + u + w + d."""
    x, u, w, d = ca.SX.sym("x", 2), ca.SX.sym("u", 2), ca.SX.sym("w", 2), ca.SX.sym("d", 2)
    model = sn.Model(x, u, w, d, x + u + w + d, name="point")
    grid = np.array([[a, b] for a in (-0.1, 0.0, 0.1) for b in (-0.1, 0.0, 0.1)])
    return PlanningProblem(model=model, noise_cov=np.eye(2) * 1e-6,
                           bias_set=sn.Ellipsoid(np.zeros(2), np.eye(2) * 1e-4), horizon=2,
                           stage_reward=GoalReward((0.3, -0.2)), inputs=grid)


def test_a_slow_build_runs_in_the_background_and_is_swapped_in(tmp_path, monkeypatch):
    monkeypatch.setenv("SETNMPC_COMPILE", "1")
    monkeypatch.setenv("SETNMPC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(kernel_cache, "COMPILE_WAIT", 0.0)
    monkeypatch.setattr(kernel_cache, "LARGE_SOURCE_BYTES", 0)  # -O0: a quick build
    monkeypatch.setattr(kernel_cache, "_WARNED", [])
    problem = _point_robot()
    state = sn.GaussianSet(sn.Ellipsoid([0.0, 0.0], np.eye(2) * 1e-3), np.eye(2) * 1e-5)
    planner = DiscreteMaxMinPlanner()            # kernel="auto"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first = planner.solve(problem, state)
        second = planner.solve(problem, state)
    told = [w for w in caught if issubclass(w.category, BackgroundCompileWarning)]
    assert len(told) == 1                         # once, however many plans
    message = str(told[0].message)
    assert "SETNMPC_COMPILE=0" in message and "kernel='interpreted'" in message
    assert first.stats["path"] == "interpreted"
    assert "compiling in the background" in first.stats["fallback_reason"]
    assert second.stats["path"] in ("interpreted", "compiled")
    assert kernel_cache.wait_for_builds(timeout=kernel_cache.COMPILE_TIMEOUT)
    third = planner.solve(problem, state)
    assert third.stats["path"] == "compiled"
    assert third.stats["fallback_reason"] is None
    assert third.value == pytest.approx(first.value, rel=1e-12)
    np.testing.assert_array_equal(third.indices, first.indices)


def test_a_forced_compile_waits_for_the_build(tmp_path, monkeypatch):
    monkeypatch.setenv("SETNMPC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(kernel_cache, "COMPILE_WAIT", 0.0)
    monkeypatch.setattr(kernel_cache, "LARGE_SOURCE_BYTES", 0)
    problem = _point_robot()
    state = sn.GaussianSet(sn.Ellipsoid([0.0, 0.0], np.eye(2) * 1e-3), np.eye(2) * 1e-5)
    plan = DiscreteMaxMinPlanner(kernel="compiled").solve(problem, state)
    assert plan.stats["path"] == "compiled"
