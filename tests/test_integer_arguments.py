"""Indices and counts are integers where they are given: no float is truncated.

Each case was once a silent wrong answer: ``position_indices=(0.7, 1.2)``
read as ``(0, 1)``, a measurement scheduled at step 1.5 never applied,
``points_per_axis=0`` scoring the centre only.
"""

from __future__ import annotations

import numpy as np
import pytest

import setnmpc as sn
from formulations import (
    PlanningProblem,
    ScheduledMeasurement,
    WallFollowingReward,
    WorstMemberReward,
)
from formulations.geometry import HalfPlane
from formulations.scenarios import paper_scenario
from setnmpc.validation import as_indices, as_int

SC = paper_scenario()
WALL = HalfPlane([0.0, 1.0], 0.0)


@pytest.mark.parametrize("bad", [1.5, 1.0, np.float64(2.0), True, np.bool_(True), "1", None])
def test_as_int_refuses_anything_but_integers(bad):
    with pytest.raises(sn.InvalidTypeError, match="count must be an integer") as info:
        as_int(bad, "count")
    assert info.value.argument == "count"


def test_as_int_accepts_python_and_numpy_integers_within_bounds():
    assert as_int(np.int64(3), "m", minimum=1) == 3
    assert type(as_int(np.uint8(3), "m")) is int
    with pytest.raises(sn.InvalidInputError, match="m must be an integer >= 1, got 0"):
        as_int(0, "m", minimum=1)
    with pytest.raises(sn.InvalidInputError, match=r"in 0\.\.2"):
        as_int(3, "i", 0, 2)


def test_as_indices():
    assert as_indices(np.array([2, 0]), "idx", size=3) == (2, 0)
    for bad in [(0.7, 1.2), (0, 1.0), np.array([0.0, 1.0]), (True, 0), "01", 3]:
        with pytest.raises(sn.InvalidTypeError, match="idx must be distinct non-negative integers"):
            as_indices(bad, "idx")
    with pytest.raises(sn.InvalidInputError, match="idx"):
        as_indices((), "idx")
    with pytest.raises(sn.InvalidInputError, match="idx"):
        as_indices((0, 3), "idx", size=3)
    assert as_indices((1, 1), "idx", distinct=False) == (1, 1)
    with pytest.raises(sn.InvalidInputError, match="distinct"):
        as_indices((1, 1), "idx")


def test_wall_following_reward_refuses_float_indices():
    with pytest.raises(TypeError, match="position_indices") as info:
        WallFollowingReward(wall=WALL, safety_distance=0.05, position_indices=(0.7, 1.2))
    assert isinstance(info.value, ValueError) and info.value.argument == "position_indices"
    with pytest.raises(ValueError, match="heading_index"):
        WallFollowingReward(wall=WALL, safety_distance=0.05, heading_index=2.0)
    with pytest.raises(ValueError, match="position_indices"):
        WallFollowingReward(wall=WALL, safety_distance=0.05, position_indices=(0, -1))
    reward = WallFollowingReward(wall=WALL, safety_distance=0.05,
                                 position_indices=np.array([0, 1]), heading_index=np.int64(2))
    assert reward.position_indices == (0, 1) and reward.heading_index == 2


def test_a_scheduled_measurement_step_is_an_integer():
    for bad in (1.5, 1.0, True):
        with pytest.raises(ValueError, match="step must be an integer >= 1"):
            ScheduledMeasurement(bad, "ranges", SC.measurement_noise_cov)
    with pytest.raises(ValueError, match="step"):
        ScheduledMeasurement(0, "ranges", SC.measurement_noise_cov)
    assert ScheduledMeasurement(np.int64(2), "ranges", SC.measurement_noise_cov).step == 2


def _problem(horizon=2, **options):
    reward = WallFollowingReward(wall=WALL, safety_distance=0.05)
    return PlanningProblem(model=SC.model, noise_cov=SC.noise_cov, bias_set=SC.bias_set,
                           horizon=horizon, stage_reward=reward, inputs=SC.inputs, **options)


@pytest.mark.parametrize("bad", [0, -1, 1.5, 2.0, True])
def test_points_per_axis_is_checked_wherever_it_is_given(bad):
    match = "points_per_axis must be an integer >= 1"
    with pytest.raises(ValueError, match=match):
        _problem(points_per_axis=bad)
    with pytest.raises(ValueError, match=match):
        sn.SetOfDensitiesFilter(SC.model, SC.initial_set, SC.noise_cov, SC.bias_set,
                                SC.measurement_noise_cov, points_per_axis=bad)
    with pytest.raises(ValueError, match=match):
        WorstMemberReward(member_reward=lambda means, cov: -means[:, 0], points_per_axis=bad)
    with pytest.raises(ValueError, match=match):
        sn.predict(SC.initial_set, SC.model, [0.0], SC.noise_cov, SC.bias_set,
                   points_per_axis=bad)
    with pytest.raises(ValueError, match=match):
        sn.update(SC.initial_set, SC.model, np.ones(3), "ranges", SC.measurement_noise_cov,
                  points_per_axis=bad)


def test_numpy_integer_counts_give_the_same_results():
    state = sn.predict(SC.initial_set, SC.model, [0.0], SC.noise_cov, SC.bias_set,
                       points_per_axis=2)
    same = sn.predict(SC.initial_set, SC.model, [0.0], SC.noise_cov, SC.bias_set,
                      points_per_axis=np.int64(2))
    np.testing.assert_array_equal(state.mean_set.shape, same.mean_set.shape)
    assert _problem(points_per_axis=np.int32(2), horizon=np.int64(2)).points_per_axis == 2


def test_ellipsoid_counts():
    e = sn.Ellipsoid([0.0, 0.0], np.eye(2))
    for call in (lambda: e.axis_points(1.0), lambda: e.boundary(10.0),
                 lambda: e.sample(2.5), lambda: e.sample(True)):
        with pytest.raises(TypeError, match="must be an integer"):
            call()
    assert e.sample(np.int64(3), rng=0).shape == (3, 2)
    gs = sn.GaussianSet(e, np.eye(2))
    with pytest.raises(TypeError, match="n must be an integer"):
        gs.sample(1.5, rng=0, mean=[0.0, 0.0])


def test_from_semi_axes_refuses_directions_that_are_not_orthonormal():
    rot = np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])
    e = sn.Ellipsoid.from_semi_axes([0.0, 0.0], [2.0, 0.5], rot)
    np.testing.assert_allclose(e.semi_axes, [2.0, 0.5], rtol=1e-12)
    sn.Ellipsoid.from_semi_axes([0.0, 0.0], [2.0, 0.5], rot * (1 + 1e-12))  # round-off
    for bad in ([[1.0, 1.0], [0.0, 1.0]], 2.0 * rot, 1e-9 * rot, [[1.0, 0.0], [1.0, 0.0]]):
        with pytest.raises(sn.InvalidInputError, match="directions must have orthonormal"):
            sn.Ellipsoid.from_semi_axes([0.0, 0.0], [2.0, 0.5], bad)


def test_the_ekf_refuses_non_finite_inputs_and_measurements():
    ekf = sn.BiasAugmentedEKF(SC.model, SC.start_state, np.eye(3) * 1e-4, SC.noise_cov, [0.0],
                              [[1e-4]], 0.01, SC.measurement_noise_cov)
    before = ekf.mean.copy()
    with pytest.raises(sn.InvalidInputError, match="u contains NaN or inf"):
        ekf.predict([np.nan])
    z = SC.model.measure(SC.start_state, "ranges")
    with pytest.raises(sn.InvalidInputError, match="z contains NaN or inf"):
        ekf.update(np.where(np.arange(z.size) == 0, np.inf, z), "ranges")
    np.testing.assert_array_equal(ekf.mean, before)


def test_a_float_measurement_row_is_refused():
    for bad in (1.5, [0.5], [0, 1.0], np.float64(0.0)):
        with pytest.raises(TypeError, match="integer row indices"):
            sn.update(SC.initial_set, SC.model, np.ones(1), bad, np.eye(1))
