"""The lane-keeping scenario: its model against solve_ivp, its plant's sensor drift,
its preset, and its parameters' checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from formulations.scenarios import PRESETS, lane_scenario
from formulations.scenarios.drifting_sensor import DriftingSensorPlant
from setnmpc import InvalidInputError, InvalidTypeError, OdeModel
from solvers.experiments import check_scenario, scenario_names


def test_bicycle_step_matches_solve_ivp():
    sc = lane_scenario()
    par = sc.parameters
    x0, delta, offset = np.array([1.0, -0.3, 0.04]), 0.02, 0.005
    w = np.array([0.1, -0.05, 0.003])

    def rhs(t, s):
        return [par.speed * np.cos(s[2]) + w[0], par.speed * np.sin(s[2]) + w[1],
                par.speed / par.wheelbase * np.tan(delta + offset) + w[2]]

    exact = solve_ivp(rhs, (0.0, par.dt), x0, rtol=1e-12, atol=1e-12).y[:, -1]
    assert isinstance(sc.model, OdeModel) and sc.model.is_sx
    np.testing.assert_allclose(sc.model.step(x0, [delta], w, [offset]), exact, atol=1e-8)
    np.testing.assert_allclose(sc.model.measure(exact, "lane"), exact[1:])


def test_plant_drift_is_bounded_paired_and_added_to_the_lateral_value():
    sc = lane_scenario()
    plant = sc.plant()
    assert isinstance(plant, DriftingSensorPlant)
    check_scenario(sc)
    steps = 400
    plant.reset(5, steps)
    drift = np.array([plant.sensor_bias(k) for k in range(steps)])
    bound = sc.parameters.sensor_bias_bound
    assert np.all(np.abs(drift) <= bound) and np.ptp(drift) > 0.2 * bound
    steps_walk = np.abs(np.diff(drift))
    assert steps_walk.max() <= 5 * sc.parameters.sensor_bias_walk
    offsets = np.array([plant.bias(k) for k in range(steps)])
    assert np.ptp(offsets) == 0.0 and abs(offsets[0, 0]) <= sc.parameters.offset_bound
    x = plant.step(0, [0.0])
    value = plant.measurements(0)["lane"]
    clean = sc.model.measure(x, "lane") + plant._v[0]
    np.testing.assert_allclose(value, clean + np.array([drift[0], 0.0]), atol=1e-15)


def test_preset_is_registered_and_checks_parameters():
    assert "lane" in PRESETS and "lane" in scenario_names()


@pytest.mark.parametrize(("overrides", "argument"), [
    ({"dt": 0.0}, "dt"),
    ({"start": (0.0, 2.0, 0.0)}, "start"),
    ({"speed": -1.0}, "speed"),
    ({"half_width": float("nan")}, "half_width"),
    ({"steering_deg": ()}, "steering_deg"),
])
def test_a_bad_parameter_value_is_refused_by_name(overrides, argument):
    with pytest.raises(InvalidInputError) as info:
        lane_scenario(**overrides)
    assert type(info.value) is InvalidInputError
    assert info.value.argument == argument and argument in str(info.value)


def test_an_unknown_parameter_is_refused_by_name():
    with pytest.raises(InvalidTypeError) as info:
        lane_scenario(speed=10.0, wheelbase_m=2.0)
    assert info.value.argument == "wheelbase_m"
    assert "['wheelbase_m']" in str(info.value) and "'wheelbase'" in str(info.value)


def test_the_preset_learns_the_steering_offset_and_the_default_carries_it_per_step():
    import setnmpc as sn

    preset = PRESETS["lane"]
    assert preset.parameters == {"steering_model": "constant", "learn_constants": True}
    assert preset.simulation["plan_error_states"] is True
    learned = preset.factory(**preset.parameters).set_filter()
    assert isinstance(learned, sn.StructuredSetFilter)
    (offset,) = learned.errors
    assert isinstance(offset, sn.Constant) and offset.learn
    assert np.allclose(offset.bound.half_widths, [0.5 * np.pi / 180.0])
    assert isinstance(lane_scenario().set_filter(), sn.SetOfDensitiesFilter)
    carried = lane_scenario(steering_model="constant").set_filter()
    assert not carried.errors[0].learn
    with pytest.raises(InvalidTypeError):
        preset.factory(**preset.parameters).set_filter(errors=offset)


@pytest.mark.parametrize(("overrides", "argument"), [
    ({"steering_model": "drift"}, "steering_model"),
    ({"learn_constants": "yes"}, "learn_constants")])
def test_a_bad_offset_model_is_refused_by_name(overrides, argument):
    with pytest.raises((InvalidInputError, InvalidTypeError)) as info:
        lane_scenario(**overrides)
    assert info.value.argument == argument
