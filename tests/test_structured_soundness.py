"""Soundness checks of the structured filter that each fail when one piece is dropped
(issue 30, item 4): the update's measurement-bias term ``K R_s^{1/2}``, the drift's
increment, and the validity check's ``EstimateLost``.

Each test drives a noise-free truth (``w = v = 0``, its mean in the prior set) with the
bounded error at its worst, so the truth must lie in the filter's mean set at every step
(every member's mean is affine in the data; the truth is a member).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import setnmpc as sn
from setnmpc import Box, Drift, PerStep, StructuredSetFilter
from setnmpc.estimation import EstimateLostWarning

A = np.array([[1.0, 0.1], [0.0, 1.0]])


def _integrator(measure: str = "position") -> sn.Model:
    """``x⁺ = A x + (0, 0.1) u + (0.1 d, 0) + w``; ``z = x₁`` (a position sensor)."""
    x, u, w, d = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("w", 2), ca.SX.sym("d", 1)
    dyn = ca.mtimes(ca.DM(A), x) + ca.vertcat(0.1 * d, 0.1 * u) + w
    return sn.Model(x, u, w, d, dyn, {"z": x[0]})


def _prior() -> sn.GaussianSet:
    return sn.GaussianSet(sn.Ellipsoid(np.zeros(2), 0.01 * np.eye(2)), 1e-4 * np.eye(2))


def test_noise_free_truth_with_the_measurement_bias_at_its_worst_stays_inside() -> None:
    """Bias ``±b`` (its bound) with random signs on every update, 40 Monte Carlo runs:
    without the term ``K R_s^{1/2}`` the truth leaves the mean set (checked: it does in
    every run within a few updates)."""
    rng = np.random.default_rng(0)
    bound = 0.05
    r = np.array([[1e-4]])
    for _ in range(40):
        filt = StructuredSetFilter(_integrator(), _prior(), 1e-4 * np.eye(2),
                                   PerStep(sn.Ellipsoid([0.0], [[0.0]])), r,
                                   measurement_bias={"z": [[bound ** 2]]})
        x = filt.state.mean_set.vertices(1, rng)[0]
        for k in range(30):
            u = np.sin(0.3 * k)
            x = A @ x + np.array([0.0, 0.1 * u])
            filt.predict([u])
            filt.update([x[0] + bound * rng.choice([-1.0, 1.0])])
            assert filt.state.mean_set.contains(x, tol=1e-9)


def test_joint_state_and_drift_stay_in_the_augmented_set_at_a_fast_drift() -> None:
    """A drift at its full rate (``h/3`` per step), reflected at its bound: the pair
    ``(x, d)`` — not only ``x`` — lies in the augmented set at every step (without the
    increment the set pins ``d`` to its first value and the pair leaves it)."""
    rng = np.random.default_rng(1)
    half, rate = 0.2, 0.2 / 3.0
    for trial in range(6):
        filt = StructuredSetFilter(_integrator(), _prior(), 1e-4 * np.eye(2),
                                   Drift(Box([0.0], [half]), [rate]), np.array([[1e-4]]))
        x = filt.state.mean_set.vertices(1, rng)[0]
        d = rng.uniform(-half, half)
        for k in range(60):
            d = float(np.clip(d + rate * (1.0 if (k // (2 + trial)) % 2 else -1.0),
                              -half, half))
            u = np.cos(0.2 * k)
            x = A @ x + np.array([0.1 * d, 0.1 * u])
            filt.predict([u])
            if k % 3 == 2:
                filt.update([x[0]])
            joint = filt.augmented_state.mean_set
            assert joint.contains(np.array([*x, d]), tol=1e-9)


def test_the_structured_filter_records_a_lost_estimate() -> None:
    """Predictions without updates grow the set past a validity limit: ``lost`` records
    the first step and state, the warning is given once, and later steps keep it."""
    filt = StructuredSetFilter(_integrator(), _prior(), 1e-4 * np.eye(2),
                               PerStep(sn.Ellipsoid([0.0], [[0.04]])), np.array([[1e-4]]),
                               validity_limits={0: 0.5}, validity_kappa=3.0)
    assert filt.lost is None
    with pytest.warns(EstimateLostWarning, match="structured"):
        for _ in range(200):
            filt.predict([1.0])
            if filt.lost is not None:
                break
    lost = filt.lost
    assert lost is not None and lost.component == 0 and lost.limit == 0.5
    half = filt.half_widths()[0] + 3.0 * np.sqrt(filt.state.cov[0, 0])
    assert half > 0.5
    assert lost.step == filt.steps
    filt.predict([1.0])
    assert filt.lost is lost                      # recorded once
