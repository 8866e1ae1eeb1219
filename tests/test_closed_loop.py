"""Closed-loop simulation: paired disturbances, bias profile, logged metrics."""

import numpy as np
import pytest

from formulations.scenarios import paper_scenario
from solvers.experiments import CONTROLLERS, ClosedLoopSettings, make_controller, simulate


def _bias_profile(plant, seed, steps):
    plant.reset(seed, steps)
    return np.array([plant.bias(k)[0] for k in range(steps)])


def test_bias_profile_is_piecewise_constant_within_the_bound():
    sc = paper_scenario()
    cfg = ClosedLoopSettings(steps=1000)
    plant = sc.plant(cfg)
    bias = _bias_profile(plant, 3, 1000)
    bound = np.sqrt(sc.bias_set.shape[0, 0])
    assert np.all(np.abs(bias) <= bound)
    jumps = np.flatnonzero(np.diff(bias) != 0) + 1
    lengths = np.diff(np.concatenate([[0], jumps]))
    assert len(jumps) >= 1000 // 120 - 1
    assert np.all((lengths >= 40) & (lengths <= 120))
    # Same seed, same disturbances: the comparison between controllers is paired.
    x0 = plant.reset(3, 1000)
    again = sc.plant(cfg)
    assert np.array_equal(again.reset(3, 1000), x0)
    assert np.array_equal(_bias_profile(again, 3, 1000), bias)
    assert np.array_equal(plant.step(0, [0.0]), again.step(0, [0.0]))
    assert not np.array_equal(bias, _bias_profile(again, 4, 1000))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_short_run_logs_consistent_metrics(controller):
    sc = paper_scenario()
    log = simulate(sc, controller, seed=0, settings=ClosedLoopSettings(steps=30))
    m = log.metrics()
    states = np.array(log.true_states)
    assert states.shape == (31, 3)
    # Recount from the logged true states, independently of the metric code.
    y = states[1:, 1]
    assert m["violation_steps"] == int(np.sum(y < sc.safety_distance))
    assert m["min_distance"] == pytest.approx(y.min())
    assert m["steps"] == 30 and not m["crash"]
    assert log.measured_steps == [7, 14, 21, 28]
    # Containment recounted from the logged estimates by support functions:
    # p ∈ E(c, X) ⊕ E(0, 9P) iff ℓᵀ(p − c) ≤ √(ℓᵀXℓ) + 3√(ℓᵀPℓ) for every direction ℓ
    # (3,600 directions sampled).
    i = list(sc.position_indices) if hasattr(sc, "position_indices") else [0, 1]
    angles = np.linspace(0.0, 2 * np.pi, 3600, endpoint=False)
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    inside = []
    for x, c, shape, cov in zip(log.true_states, log.centers, log.shapes, log.covs,
                                strict=False):
        reach = (np.sqrt(np.einsum("gi,ij,gj->g", dirs, shape[np.ix_(i, i)], dirs))
                 + 3 * np.sqrt(np.einsum("gi,ij,gj->g", dirs, cov[np.ix_(i, i)], dirs)))
        inside.append(bool(np.all(dirs @ (x[i] - c[i]) <= reach + 1e-12)))
    inside = inside[-len(log.contained):]
    assert m["containment_rate"] == pytest.approx(np.mean(inside), abs=1e-12)


def test_all_controllers_see_the_same_plant_noise():
    sc = paper_scenario()
    cfg = ClosedLoopSettings(steps=5)
    logs = [simulate(sc, c, seed=11, settings=cfg) for c in CONTROLLERS]
    starts = [log.true_states[0] for log in logs]
    assert all(np.array_equal(starts[0], s) for s in starts)
    assert all(np.array_equal(log.true_bias, logs[0].true_bias) for log in logs)


def test_bad_settings_and_controller():
    with pytest.raises(ValueError, match="steps"):
        ClosedLoopSettings(steps=0)
    with pytest.raises(ValueError, match="bias_jump"):
        ClosedLoopSettings(bias_jump_min=50, bias_jump_max=10)
    with pytest.raises(ValueError, match=r"unknown controller 'lqr'.*sets-of-densities, ekf"):
        simulate(paper_scenario(), "lqr", seed=0, settings=ClosedLoopSettings(steps=2))


def test_controllers_use_the_reward_they_are_named_for():
    sc = paper_scenario()
    cfg = ClosedLoopSettings(steps=1, set_kappa=2.0, margin_kappa=3.0)
    rewards = {c: make_controller(c, sc, cfg).problem.stage_reward for c in CONTROLLERS}
    assert (rewards["sets-of-densities"].use, rewards["sets-of-densities"].kappa) == ("set", 2.0)
    assert (rewards["ekf"].use, rewards["ekf"].kappa) == ("mean", 0.0)
    assert (rewards["ekf-margin"].use, rewards["ekf-margin"].kappa) == ("mean", 3.0)
    with pytest.raises(ValueError, match="set_kappa"):
        ClosedLoopSettings(set_kappa=-1.0)
