"""The set-of-densities filter over long runs: bounded where information lasts, an
enclosure throughout, and a reported loss (not garbage) where it fades."""

import warnings
from pathlib import Path

import numpy as np
import pytest

from formulations.scenarios import paper_scenario
from formulations.scenarios.reference_path import reference_path
from setnmpc import EstimateLost, EstimateLostWarning
from solvers.experiments import ClosedLoopSettings, load_scenario, simulate

ROOT = Path(__file__).resolve().parent.parent

NORMAL = np.array([0.0, 1.0, 0.0])


def run_filter(scenario, path, noisy, stop_when_lost=True):
    """Filter alone on a reference path: normal half-widths, containment per step."""
    flt = scenario.set_filter()
    widths, inside = [], []
    for k, u in enumerate(path.inputs):
        flt.predict([u])
        if (k + 1) % scenario.measurement_period == 0:
            flt.update(path.ranges[k], "ranges")
        state = flt.state
        # as the campaigns measure it: the position in the mean set (⊕ 3σ with noise)
        target = (state.confidence_set(3.0) if noisy else state.mean_set).project([0, 1])
        inside.append(bool(target.contains(path.states[k + 1, :2], tol=1e-9)))
        widths.append(float(np.sqrt(NORMAL @ state.mean_set.shape @ NORMAL)))
        assert np.all(np.linalg.eigvalsh(state.mean_set.shape) >= -1e-12)
        assert np.all(np.linalg.eigvalsh(state.cov) >= -1e-12)
        if stop_when_lost and flt.lost is not None:
            break
    return flt, np.array(widths), np.array(inside)


def mapped(length_m, spacing=3.0):
    count = int(length_m // spacing) + 2
    return paper_scenario(landmarks=tuple((spacing * i, 1.0) for i in range(count)))


def test_mapped_layout_stays_bounded_for_ten_thousand_steps():
    sc = mapped(100, spacing=6.0)
    path = reference_path(sc, 10_000, seed=21)
    flt, widths, inside = run_filter(sc, path, noisy=True)
    assert flt.lost is None
    assert widths.max() < 0.03                   # centimetres for 100 m of walking
    assert np.median(widths[5000:]) < 0.01       # and no drift upwards
    assert inside.mean() >= 0.999


def test_noise_free_truth_stays_in_the_mean_set():
    """A member mean of the initial set, no noise, a bias inside its bound: 100 %."""
    sc = mapped(30)
    path = reference_path(sc, 3000, seed=5, noisy=False)
    flt, _, inside = run_filter(sc, path, noisy=False)
    assert flt.lost is None
    assert inside.all()


def test_paper_layout_reports_the_loss_instead_of_diverging_silently():
    """Past the last landmark the information fades: the enclosure holds, and once the
    heading half-width passes 30° the filter says so."""
    sc = paper_scenario()
    path = reference_path(sc, 10_000, seed=7, noisy=False)
    with pytest.warns(EstimateLostWarning):
        flt, widths, inside = run_filter(sc, path, noisy=False)
    assert isinstance(flt.lost, EstimateLost)
    assert flt.lost.component == 2 and flt.lost.half_width > flt.lost.limit
    assert inside.all()
    # before the loss the set grows, but by less than tenfold in any 100 steps
    growth = widths[100:] / widths[:-100]
    assert growth.max() < 10.0
    assert widths[250:300].max() < 0.02          # while the landmarks are in view


def test_validity_limits_are_checked():
    sc = paper_scenario()
    with pytest.raises(ValueError, match="validity_limits keys"):
        sc.set_filter(validity_limits={3: 0.5})
    with pytest.raises(ValueError, match=r"validity_limits\[2\] must be > 0"):
        sc.set_filter(validity_limits={2: 0.0})
    with pytest.raises(TypeError, match="validity_limits must be a mapping"):
        sc.set_filter(validity_limits=[0.5])


def _long_run(seed, steps, lost="error"):
    """The set controller on the ``long`` preset, shortened to ``steps``, with the
    combined gain and ``set_kappa`` 2 these runs were written for (the defaults before
    round three, ``docs/scenarios/long-round2-defaults.toml``; docs/filter_stability.md:
    the combined gain keeps the mean set small for longer; with the one configuration's
    Kalman gain seed 3 halts at step 427)."""
    scenario = load_scenario(str(ROOT / "docs" / "scenarios" / "long-round2-defaults.toml"))
    scenario = scenario.with_steps(steps)
    with warnings.catch_warnings():
        warnings.simplefilter(lost, EstimateLostWarning)
        return simulate(scenario.build(), "sets-of-densities", seed, scenario.settings)


def test_long_closed_loop_past_the_last_landmark():
    """Three metres past the last landmark (the ``long`` preset, shortened for CI)."""
    log = _long_run(3, 600)
    metrics = log.metrics()
    assert not metrics["crash"]
    assert metrics["steps"] == 600 and log.estimate_lost is None
    assert metrics["containment_rate"] >= 0.999
    assert np.asarray(log.true_states)[-1, 0] > 5.5


def test_long_seed_35_backs_away_instead_of_crashing():
    """The run that crashed while the graded penalty stopped grading at contact
    (every candidate's set overlapped the wall; ``tests/test_overlap_penalty.py``)."""
    log = _long_run(35, 760, lost="ignore")
    metrics = log.metrics()
    assert not metrics["crash"]
    assert metrics["min_distance"] > 0.0
    assert metrics["containment_rate"] >= 0.999
    assert log.estimate_lost is not None                 # it stops, having said why


def test_closed_loop_halts_when_the_estimate_is_lost():
    sc = paper_scenario(heading_validity_deg=8.0)   # lost within the first steps
    log = simulate(sc, "sets-of-densities", 0, ClosedLoopSettings(steps=300))
    assert log.estimate_lost is not None
    assert log.metrics()["estimate_lost_step"] == log.estimate_lost.step
    assert log.metrics()["steps"] == log.estimate_lost.step < 300
    keep_going = simulate(sc, "sets-of-densities", 0,
                          ClosedLoopSettings(steps=60, stop_on_estimate_lost=False))
    assert keep_going.metrics()["steps"] == 60
