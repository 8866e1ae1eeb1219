"""Learned constants (setnmpc.learning): exactness against a batch least-squares oracle,
coverage by Monte Carlo, unobservable directions, noise-free worst cases, bad input.

The system: ``x⁺ = A x + B_d d + b u + w``, ``z = (x₁ + p₁ + p₂, x₁ + x₂) + v`` with
``p`` in a box; ``p₁ − p₂`` reaches no measurement (unobservable, its bound must stay),
``p₁ + p₂`` is learned. The oracle stacks the measurement equations of a whole run
(``z_k = H Φ_k x₀ + H Σ_i Φ_{k,i} w_i + H_p p + v_k``), whitens them by their exact
covariance and solves them with ``numpy.linalg.lstsq``: its information about ``θ``
(``p = Π θ``) is what any filter can know.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.stats import chi2

import setnmpc as sn
from setnmpc.errors import InvalidInputError, InvalidTypeError

A = np.array([[1.0, 0.1], [0.0, 0.95]])
BD = np.array([[0.0], [0.1]])
BU = np.array([0.0, 0.1])
CW = 1e-4 * np.eye(2)
R = 0.02 ** 2 * np.eye(2)
C0 = 1e-3 * np.eye(2)
H = np.array([[1.0, 0.0], [1.0, 1.0]])
HP = np.array([[1.0, 1.0], [0.0, 0.0]])
STEPS = 15


def _model() -> sn.Model:
    x, u, w = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("w", 2)
    d, p = ca.SX.sym("d", 1), ca.SX.sym("p", 2)
    dyn = ca.mtimes(ca.DM(A), x) + ca.DM(BD) * d + ca.DM(BU) * u + w
    return sn.Model(x, u, w, d, dyn, {"z": ca.vertcat(x[0] + p[0] + p[1], x[0] + x[1])}, p=p)


def _filter(half: float, d_max: float, prior: float, learn: bool = True,
            **options: object) -> sn.StructuredSetFilter:
    init = sn.GaussianSet(sn.Ellipsoid(np.zeros(2), prior ** 2 * np.eye(2)), C0)
    return sn.StructuredSetFilter(
        _model(), init, CW, sn.PerStep(sn.Ellipsoid([0.0], [[d_max ** 2]])), R,
        parameters=sn.Constant(sn.Box([0.0, 0.0], [half, half]), learn=learn),
        **options)  # type: ignore[arg-type]


def _inputs(k: int) -> float:
    return 0.5 * np.sin(0.4 * k)


def _simulate(filt: sn.StructuredSetFilter, p: np.ndarray, x0: np.ndarray,
              d: np.ndarray, rng: np.random.Generator | None, steps: int = STEPS):
    """Run plant and filter; yield after every update (truth x, filter)."""
    x = x0.copy()
    for k in range(steps):
        w = np.zeros(2) if rng is None else rng.multivariate_normal(np.zeros(2), CW)
        x = A @ x + BD[:, 0] * d[k] + BU * _inputs(k) + w
        filt.predict([_inputs(k)])
        v = np.zeros(2) if rng is None else rng.multivariate_normal(np.zeros(2), R)
        filt.update(H @ x + HP @ p + v)
        yield x


def _oracle_information(half: float, steps: int = STEPS) -> np.ndarray:
    """``Fᵀ Σ⁻¹ F`` of the stacked run (θ coordinates), by lstsq of the whitened stack."""
    n_z = 2 * steps
    phi = [np.linalg.matrix_power(A, k + 1) for k in range(steps)]
    big = np.zeros((n_z, n_z))
    for k in range(steps):
        for j in range(steps):
            rk, rj = slice(2 * k, 2 * k + 2), slice(2 * j, 2 * j + 2)
            cov = H @ phi[k] @ C0 @ phi[j].T @ H.T
            for i in range(min(k, j) + 1):   # w_i reaches x_{k+1} through A^{k-i}
                cov = cov + H @ np.linalg.matrix_power(A, k - i) @ CW @ \
                    np.linalg.matrix_power(A, j - i).T @ H.T
            if k == j:
                cov = cov + R
            big[rk, rj] = cov
    f = np.vstack([HP @ (half * np.eye(2)) for _ in range(steps)])
    chol = np.linalg.cholesky(big)
    white = np.linalg.solve(chol, f)
    # information = inverse of lstsq's covariance (pinv: the unobservable direction is 0)
    pinv = np.linalg.lstsq(white, np.eye(n_z), rcond=None)[0]
    return np.linalg.pinv(pinv @ pinv.T)


def test_information_equals_batch_least_squares_and_kalman_noise_is_white() -> None:
    filt = _filter(0.1, 0.05, 0.05, gain="kalman")
    for _ in _simulate(filt, np.zeros(2), np.zeros(2), np.zeros(STEPS), None):
        pass
    info = filt.information()
    np.testing.assert_allclose(info, _oracle_information(0.1), rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(filt._state.moments.noise, info, rtol=1e-10, atol=1e-12)


def test_combined_gain_noise_covariance_against_monte_carlo() -> None:
    """Q = Cov(g) of a non-Kalman gain against the spread of y − M θ over runs."""
    rng = np.random.default_rng(5)
    samples = []
    for _ in range(150):
        filt = _filter(0.1, 0.0, 0.0, gain="combined", lam=5.0)
        for _ in _simulate(filt, np.zeros(2), rng.multivariate_normal(np.zeros(2), C0),
                           np.zeros(STEPS), rng, steps=8):
            pass
        ms = filt._state.mean_set
        samples.append(-ms.center[filt.learned.start:])       # y (θ = 0, ζ = 0)
    q = filt._state.moments.noise
    emp = np.cov(np.array(samples).T)
    ones = np.ones(2) / np.sqrt(2)
    ratio = float(ones @ emp @ ones / (ones @ q @ ones))
    assert 0.7 < ratio < 1.35          # 150 samples: ±3 sd of a variance ≈ ±0.35
    assert not np.allclose(q, filt.information(), rtol=0.05)   # not white: Q ≠ M


def test_unobservable_direction_keeps_its_bound_exactly() -> None:
    filt = _filter(0.1, 0.05, 0.05, gain="kalman")
    diff = np.array([1.0, -1.0])
    for _ in _simulate(filt, np.array([0.05, -0.02]), np.zeros(2), np.zeros(STEPS),
                       np.random.default_rng(1)):
        ps = filt.constant_set(0)
        # the learned direction is (1, 1) to rounding: its Gaussian term leaks ~1e-9
        assert ps.support(diff) - diff @ ps.center == pytest.approx(0.2, rel=1e-8)


def test_learned_width_equals_oracle_without_bounded_errors() -> None:
    """No bounded error anywhere: the learned half-width along p₁ + p₂ is the oracle's
    χ_1 √(uᵀ M⁻¹ u) exactly."""
    half = 1.0
    filt = _filter(half, 0.0, 0.0, gain="kalman", learning_confidence=0.9,
                   confidence_over="step")
    for _ in _simulate(filt, np.zeros(2), np.zeros(2), np.zeros(STEPS), None):
        pass
    u = np.array([1.0, 1.0]) / np.sqrt(2.0)          # θ coordinates: p = half · θ
    oracle = _oracle_information(half)
    lam, vec = np.linalg.eigh(oracle)
    assert abs(vec[:, -1] @ u) == pytest.approx(1.0)
    width = np.sqrt(chi2.isf(0.1, 1)) / np.sqrt(lam[-1]) * half
    ps = filt.constant_set(0)
    assert ps.support(u) - u @ ps.center == pytest.approx(width, rel=1e-6)


def test_coverage_at_the_stated_level_and_not_far_above() -> None:
    """Per-step level 0.9, no bounded errors: the truth p is inside in 90 % of runs
    (binomial ±3 sd over 300 runs: 0.85-0.95) — neither below the level nor far above."""
    rng = np.random.default_rng(11)
    inside = []
    for _ in range(300):
        filt = _filter(1.0, 0.0, 0.0, gain="kalman", learning_confidence=0.9,
                       confidence_over="step")
        p = rng.uniform(-0.2, 0.2, 2)
        for _ in _simulate(filt, p, rng.multivariate_normal(np.zeros(2), C0),
                           np.zeros(STEPS), rng, steps=8):
            pass
        inside.append(bool(filt.constant_set(0).contains(p, tol=1e-12)))
    assert 0.85 <= np.mean(inside) <= 0.95


def test_noise_free_truth_inside_at_every_step_with_worst_bounded_errors() -> None:
    """w = v = 0 and the truth's mean in the prior set: g = 0, so the truth (p and x)
    lies in the learned set at any level, while the per-step error sits at its bound
    with alternating sign (what the Minkowski terms of the bounded errors must carry)."""
    d_max = 0.05
    for gain in ("kalman", "combined"):
        filt = _filter(0.1, d_max, 0.05, gain=gain, learning_confidence=0.01,
                       confidence_over="step", window=3)
        p = np.array([0.08, 0.07])
        d = d_max * np.where(np.arange(40) % 5 < 2, 1.0, -1.0)
        for x in _simulate(filt, p, np.array([0.03, -0.04]), d, None, steps=40):
            assert filt.constant_set(0).contains(p, tol=1e-9)
            assert filt.state.mean_set.contains(x, tol=1e-9)


def test_learning_never_widens_the_carried_set() -> None:
    """The reported set is the better of the carried one and the learned candidates
    (log-volume of the box on x); the carried z-rows fold as without learning."""
    rng = np.random.default_rng(2)
    carried = _filter(0.1, 0.05, 0.05, learn=False)
    learned = _filter(0.1, 0.05, 0.05)
    p = np.array([0.05, 0.01])
    d = rng.uniform(-0.05, 0.05, STEPS)
    seq = np.random.default_rng(3)
    for _ in _simulate(carried, p, np.zeros(2), d, seq):
        pass
    for _ in _simulate(learned, p, np.zeros(2), d, np.random.default_rng(3)):
        pass
    size = learned.layout.size
    np.testing.assert_allclose(learned._state.mean_set.half_widths()[:size],
                               carried._state.mean_set.half_widths(), rtol=1e-9)
    assert np.sum(np.log(learned.half_widths())) <= np.sum(np.log(carried.half_widths())) + 1e-12


@pytest.mark.parametrize("level, error", [(0.0, InvalidInputError), (1.0, InvalidInputError),
                                          (1.5, InvalidInputError), ("x", InvalidTypeError)])
def test_confidence_outside_the_unit_interval_is_refused(level: object,
                                                         error: type) -> None:
    with pytest.raises(error) as info:
        _filter(0.1, 0.05, 0.05, learning_confidence=level)
    assert info.value.argument == "learning_confidence"


def test_unknown_confidence_over_is_refused() -> None:
    with pytest.raises(InvalidInputError) as info:
        _filter(0.1, 0.05, 0.05, confidence_over="ever")
    assert info.value.argument == "confidence_over"


def test_learn_must_be_a_bool() -> None:
    with pytest.raises(InvalidTypeError) as info:
        sn.Constant(sn.Box([0.0], [1.0]), learn="yes")  # type: ignore[arg-type]
    assert info.value.argument == "learn"


def test_learning_what_no_measurement_sees_is_refused() -> None:
    """A parameter that no measurement uses, and a dynamics constant on a state no
    measurement sees: nothing to learn from."""
    x, u, w = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("w", 2)
    d, p = ca.SX.sym("d", 1), ca.SX.sym("p", 2)
    dyn = ca.vertcat(x[0] + u, x[1] + d) + w
    model = sn.Model(x, u, w, d, dyn, {"z": x[0] + p[0]}, p=p)
    init = sn.GaussianSet(sn.Ellipsoid(np.zeros(2), 0.01 * np.eye(2)), C0)
    box = sn.Box([0.0, 0.0], [0.1, 0.1])
    with pytest.raises(InvalidInputError) as info:
        sn.StructuredSetFilter(model, init, CW, sn.PerStep(sn.Ellipsoid([0.0], [[0.01]])),
                               R[:1, :1], parameters=sn.Constant(box, learn=True))
    assert info.value.argument == "parameters"
    with pytest.raises(InvalidInputError) as info:
        sn.StructuredSetFilter(model, init, CW, sn.Constant(sn.Box([0.0], [0.1]), learn=True),
                               R[:1, :1], parameters=sn.Constant(box))
    assert info.value.argument == "errors"


def test_committed_coverage_result_meets_its_statements() -> None:
    """docs/results/learned-coverage.json (docs/learned_coverage.py, 10⁴ runs): the
    nominal coverage within 3 binomial sd of its level, the bounded one ≥ its level."""
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "docs" / "results" / "learned-coverage.json"
    record = json.loads(path.read_text(encoding="utf-8"))
    nominal, bounded = record["nominal"], record["bounded"]
    assert abs(nominal["inside_last_step"] - nominal["level"]) <= 3 * nominal["binomial_sd"]
    assert bounded["inside_every_step"] >= bounded["level"]
    assert bounded["median_learned_over_prior_width"] < 1.0
