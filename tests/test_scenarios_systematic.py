"""The scenarios whose systematic errors are not a random walk: what the plants draw."""

from __future__ import annotations

import numpy as np
import pytest

from formulations.scenarios import PRESETS
from formulations.scenarios.plant import SimulatedPlant
from formulations.scenarios.survey_error import SurveyErrorPlant
from setnmpc import Ellipsoid
from solvers.experiments import ClosedLoopSettings, simulate
from solvers.experiments._presets import PRESETS as CAMPAIGN_PRESETS


def _scenario(name):
    preset = PRESETS[name]
    return preset.factory(**preset.parameters)


def test_survey_error_is_bounded_and_paired_with_the_exact_map():
    sc = _scenario("landmark-bias")
    paper = _scenario("paper")
    plant, exact = sc.plant(), paper.plant()
    assert isinstance(plant, SurveyErrorPlant)
    b = sc.parameters.landmark_offset_bound
    for seed in range(5):
        x0, y0 = plant.reset(seed, 70), exact.reset(seed, 70)
        np.testing.assert_array_equal(x0, y0)
        assert np.all(np.linalg.norm(plant.offsets, axis=1) <= b)
        for k in range(70):
            u = np.array([0.01 * np.sin(k)])
            np.testing.assert_array_equal(plant.step(k, u), exact.step(k, u))
            z, z_exact = plant.measurements(k), exact.measurements(k)
            if "ranges" in z:
                p = plant.state[:2]
                true_ranges = np.linalg.norm(p - plant.true_landmarks, axis=1)
                # the same noise as the exact-map plant, on the ranges to the true landmarks
                noise = z_exact["ranges"] - np.linalg.norm(p - sc.landmarks, axis=1)
                np.testing.assert_allclose(z["ranges"], true_ranges + noise, atol=1e-12)
                assert np.all(np.abs(z["ranges"] - z_exact["ranges"]) <= b + 1e-12)
    offsets = []
    for seed in range(400):
        plant.reset(seed, 1)
        offsets.append(plant.offsets)
    r = np.linalg.norm(np.concatenate(offsets), axis=1)
    # uniform in the disc: P(r <= b/2) = 1/4
    assert np.mean(r <= b / 2) == pytest.approx(0.25, abs=0.04)


def test_set_filter_encloses_the_truth_with_the_survey_error():
    sc = CAMPAIGN_PRESETS["landmark-bias"].with_steps(120)
    built = sc.build()
    assert built.set_filter().state is not None
    for seed in (1, 2):
        log = simulate(built, "sets-of-densities", seed, sc.settings)
        assert log.metrics()["containment_rate"] == 1.0


def test_ekf_inflates_its_range_noise():
    sc = _scenario("landmark-bias")
    b, s = sc.parameters.landmark_offset_bound, sc.parameters.range_sigma
    np.testing.assert_allclose(np.diag(sc.ekf_measurement_noise_cov), s**2 + b**2 / 3)
    np.testing.assert_allclose(sc.measurement_bias_shape, 3 * b**2 * np.eye(3))
    assert _scenario("paper").measurement_bias_shape is None


def test_adversarial_bias_turns_towards_the_wall_throughout():
    sc = _scenario("adversarial")
    plant = sc.plant()
    plant.reset(3, 200)
    d = np.array([plant.bias(k)[0] for k in range(200)])
    np.testing.assert_array_equal(d, -sc.parameters.bias_bound)


def test_switching_bias_pieces_last_3_to_10_steps():
    preset = CAMPAIGN_PRESETS["switching"]
    plant = preset.build().plant(preset.settings)
    plant.reset(0, 2000)
    d = np.array([plant.bias(k)[0] for k in range(2000)])
    change = np.flatnonzero(np.diff(d) != 0) + 1
    lengths = np.diff(np.concatenate([[0], change]))
    assert lengths.min() >= 3 and lengths.max() <= 10
    assert np.all(np.abs(d) <= preset.build().parameters.bias_bound)


def test_fixed_bias_outside_the_bound_is_refused():
    sc = _scenario("paper")
    with pytest.raises(ValueError, match="outside bias_set"):
        SimulatedPlant(sc.model, sc.initial_set, sc.noise_cov, sc.bias_set, fixed_bias=[1.0])
    with pytest.raises(ValueError, match="fixed_bias must be"):
        SimulatedPlant(sc.model, sc.initial_set, sc.noise_cov, sc.bias_set, fixed_bias=[0, 0])
    with pytest.raises(ValueError, match="bias_profile"):
        PRESETS["paper"].factory(bias_profile="sideways")
    with pytest.raises(ValueError, match="landmark_offset_bound"):
        PRESETS["paper"].factory(landmark_offset_bound=-0.1)
    assert Ellipsoid([0.0], [[1.0]]).contains([1.0])


def test_multi_stage_runs_in_closed_loop():
    sc = CAMPAIGN_PRESETS["paper"]
    log = simulate(sc.build(), "multi-stage", 5, ClosedLoopSettings(steps=30))
    assert log.controller == "multi-stage" and len(log.inputs) == 30
