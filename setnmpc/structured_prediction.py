"""Prediction and measurement update of a structured set of densities.

The mean set is an :class:`~setnmpc.Ellipsotope` over the augmented state ``z``
(``setnmpc.structured_models``); the covariance ``C`` lives on ``x`` (error states
carry no noise). Each step fits one affine model over the set, exactly as the
ellipsoidal path does, and then applies it to **every** generator and term, so the
only approximation besides the fit is the folding of old terms:

- prediction: the fit ``a ≈ b + A (z − c) + B (s − ŝ)`` of the augmented dynamics
  over the set's bounding ellipsoid (the same compiled kernels as
  :func:`setnmpc.predict_batch`), then
  ``c⁺ = b``, ``G⁺ = A G``, ``L_j⁺ = A L_j``, new terms ``B_s D^{1/2}`` (per-step
  errors), ``B_δ diag(rate)`` (drift increments, one segment each) and, with
  ``inflate``, one segment ``r_k e_k`` per component of the remainder bound
  ``|ε_k| ≤ r_k`` over that ellipsoid (which contains the set, so the bound holds
  on it); ``C⁺ = A C Aᵀ + B_w C_w B_wᵀ``;
- update: the fit ``h ≈ h₀ + H (z − c)`` over the bounding ellipsoid of the
  ``(x, p)`` coordinates, a gain ``K`` whose error-state rows are zero (the
  parameters are *considered*, never estimated: their bound stays exact), then
  ``c' = c + K (z − h₀)``, every generator and term mapped by ``I − K H`` (which
  adds ``−K H_p Π`` to a parameter's generators), new terms ``K R_s^{1/2}`` and
  ``K r_k e_k`` for the measurement bias and remainder, and the Joseph form for
  ``C'``.
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np

from .ellipsotope import Ellipsotope
from .learning import Learned, information_gain, moments_update, theta_columns
from .model import Model
from .prediction import _predict_batch
from .structured_models import Layout
from .update import _update_batch, gain_matrix, joseph

Gain = Literal["kalman", "combined"]


class StructuredState(NamedTuple):
    """A structured set of densities over ``z``: the mean set and ``C`` (size ``z``)."""

    mean_set: Ellipsotope
    cov: np.ndarray
    persistent: int
    """The first ``persistent`` terms are constant errors (never folded)."""
    learned: Learned | None = None
    """Where the learned constants live (their accumulator rows follow ``z``)."""
    moments: Moments | None = None
    """The covariance of the learning's Gaussian part (with learned constants)."""


class Moments(NamedTuple):
    """Second moments of the Gaussian part ``g_k = Σ_i J_i n_i`` of ``y_k``.

    ``noise = Cov(g_k)`` (``Q_k``) and ``cross = Cov(ε, g_k)`` with ``ε`` the member's
    state error (shape ``(n, r)``). With the Kalman gain the innovations are white and
    ``Q_k = M_k``; with any other gain they are not, and the recursion of
    :func:`setnmpc.learning.moments_update` keeps ``Q_k`` exact.
    """

    noise: np.ndarray
    cross: np.ndarray


def _fold(ms: Ellipsotope, state: StructuredState, window: int, method: str) -> Ellipsotope:
    """Fold to ``window`` terms, ranked and weighed on the rows of ``z`` only: those fold
    exactly as without learning (so the carried set is the ``learn=False`` one and the
    reported set never wider), the accumulator rows are carried along soundly. (Weighing
    by each term's image in the learned set instead was measured worse on
    ``landmark-bias``: y 5.98 against 5.04 cm at step 300, steering bias 0.5 mm.)"""
    if state.learned is None:
        return ms.fold(window, keep=state.persistent, method=method)
    size = state.learned.start
    return ms.fold(window, keep=state.persistent, weigh=np.eye(size, ms.dim), method=method)


def _segments(matrix: np.ndarray, scales: np.ndarray) -> list[np.ndarray]:
    """One rank-1 term ``s_k m_k`` per column with ``s_k > 0``."""
    return [matrix[:, [k]] * s for k, s in enumerate(scales) if s > 0.0]


def predict_structured(state: StructuredState, u: np.ndarray, dyn: Model, lay: Layout,
                       c_w: np.ndarray, m: int, weight: float, inflate: bool,
                       window: int, fold: str = "smallest") -> tuple[StructuredState, float]:
    """One prediction of a structured set (checked arguments; see the module notes).

    Returns
    -------
    StructuredState
        The predicted set, folded to ``window`` terms, drifts clamped.
    float
        The fit's largest residual.
    """
    ms = state.mean_set
    nd, total = lay.n_dyn, ms.dim
    dyn_rows = np.arange(nd)
    box = ms._project(dyn_rows).bounding_ellipsoid()
    bias = lay.step_bias_set()
    out = _predict_batch(box.center[None], box.shape[None], state.cov[None, :nd, :nd],
                          u[None], dyn, c_w, bias, m, weight, inflate)
    a_full = np.eye(total)
    a_full[:nd, :nd] = out.A[0]
    b_step = np.zeros((total, lay.n_step))
    b_step[:nd] = out.B_d[0]
    # the error states' own dynamics are known exactly (e_c⁺ = e_c, e_r⁺ = e_r + δ):
    # write them in instead of their least-squares fit, so a constant keeps its bound
    # bit for bit
    n = lay.n
    a_full[n:nd] = np.eye(total)[n:nd]
    b_step[n:nd] = 0.0
    for rows, cols, _ in lay.drifts:
        b_step[rows, cols] = 1.0
    center = ms.center.copy()
    center[:n] = out.centers[0][:n]
    terms = [a_full @ t for t in ms.terms]
    for cols, model in lay.step_models:
        root = b_step[:, cols] @ model.bound.sqrt
        if np.any(root):
            terms.append(root)
    for _, cols, drift in lay.drifts:
        terms += _segments(b_step[:, cols], drift.rate)
    if out.remainders is not None:
        terms += _segments(np.eye(total)[:, :n], out.remainders[0][:n])
    cov = np.zeros((lay.size, lay.size))
    cov[:n, :n] = out.covs[0][:n, :n]
    new = Ellipsotope._new(center, a_full @ ms.generators, terms)
    new = clamp_drift(new, lay)
    moments = state.moments
    if moments is not None:
        moments = Moments(moments.noise, out.A[0][:n, :n] @ moments.cross)
    return (StructuredState(_fold(new, state, window, fold), cov, state.persistent,
                            state.learned,
                            moments), float(out.residuals[0]))


def clamp_drift(ms: Ellipsotope, lay: Layout) -> Ellipsotope:
    """Keep each drift inside its amplitude bound by a sound intersection.

    The true drift ``e_i`` always lies in ``[ê_i − h_i, ê_i + h_i]``. When the set's
    extent along ``e_i`` exceeds that interval, ``M ∩ {|e_i − ê_i| ≤ h_i}`` is
    enclosed by ``proj_{¬i}(M) × [ê_i ± h_i]``: row ``i`` of ``c``, ``G`` and every
    term is replaced by ``ê_i`` and a new segment ``h_i e_i`` (the correlation of
    ``e_i`` with the rest is dropped, the bound kept). Valid because error states
    carry no covariance (their gain rows are zero), so every member's ``e_i`` is
    the true one's.

    Parameters
    ----------
    ms : Ellipsotope
        The predicted set over ``z``.
    lay : Layout
        Where the drifts are.

    Returns
    -------
    Ellipsotope
        ``ms`` or its enclosure with the clamped rows.
    """
    if not lay.drifts:
        return ms
    center, gens = ms.center.copy(), ms.generators.copy()
    terms = [t.copy() for t in ms.terms]
    changed = False
    for rows, _, drift in lay.drifts:
        for row, mid, half in zip(rows, drift.center, drift.bound.half_widths, strict=True):
            extent = (abs(center[row] - mid) + np.abs(gens[row]).sum()
                      + sum(float(np.linalg.norm(t[row])) for t in terms))
            if extent <= half:
                continue
            changed = True
            center[row] = mid
            gens[row] = 0.0
            for t in terms:
                t[row] = 0.0
            seg = np.zeros((ms.dim, 1))
            seg[row, 0] = half
            terms.append(seg)
    if not changed:
        return ms
    return Ellipsotope._new(center, gens, [t for t in terms if np.any(t)])


def update_structured(state: StructuredState, z: np.ndarray, names: list[str], meas: Model,
                      lay: Layout, r_cov: np.ndarray, r_bias: np.ndarray | None, gain: Gain,
                      lam: float, m: int, weight: float, inflate: bool,
                      window: int, fold: str = "smallest"
                      ) -> tuple[StructuredState, np.ndarray]:
    """One measurement update of a structured set (checked arguments; module notes).

    The combined gain minimizes ``tr C'_xx + λ tr S'_xx`` with the spread
    ``S = G Gᵀ + Σ_j L_j L_jᵀ`` and the error terms' spread ``R_e`` in measurement
    space; with the error-state rows of ``K`` fixed at zero the objective splits by
    rows and its minimizer is the x-rows of ``(C + λS) Hᵀ (H (C + λS) Hᵀ + R + λR_e)⁻¹``
    (``tests/test_structured_filter.py`` checks it against a general optimizer).

    Returns
    -------
    StructuredState
        The posterior set, folded to ``window`` terms.
    numpy.ndarray, shape (size, k)
        The gain ``K`` (zero error-state rows).
    """
    ms = state.mean_set
    rows = lay.measured_rows
    box = ms._project(rows).bounding_ellipsoid()
    cov_m = state.cov[np.ix_(rows, rows)]
    fit = _update_batch(box.center[None], box.shape[None], cov_m[None], meas, names, None,
                         r_cov, None, z[None], "kalman", 0.0, m, weight, inflate)
    k = r_cov.shape[0]
    H = np.zeros((k, lay.size))
    H[:, rows] = fit.H[0]
    total = ms.dim
    bias_root = None
    if r_bias is not None and np.any(r_bias):
        val, vec = np.linalg.eigh(0.5 * (r_bias + r_bias.T))
        bias_root = vec * np.sqrt(np.clip(val, 0.0, None))
    remainder = None if fit.remainders is None else fit.remainders[0]
    r_e = np.zeros((k, k)) if bias_root is None else bias_root @ bias_root.T
    if remainder is not None:
        r_e = r_e + np.diag(remainder ** 2)
    weight_cov = state.cov if gain == "kalman" else state.cov + lam * ms.spread[
        :lay.size, :lay.size]
    K = gain_matrix(weight_cov[None], H[None], (r_cov + (lam * r_e if gain == "combined"
                                                            else 0.0))[None])[0]
    K[lay.n:] = 0.0                               # error states are considered only
    k_full, h_full, moments = K, H, state.moments
    if state.learned is not None and moments is not None:
        # the accumulator rows: J = S_kᵀ Σ_k⁻¹ (setnmpc.learning); with K_full = [K; −J]
        # one map I − K_full H_full adds J H (member − centre) to every column's rows,
        # −J ν_k to the centre's and [K; −J] to the bias and remainder terms
        info = information_gain(H, state.cov, r_cov,
                                theta_columns(ms, state.learned)[:lay.size])
        k_full = np.vstack([K, -info])
        n = lay.n
        moments = Moments(*moments_update(moments.noise, moments.cross, state.cov[:n, :n],
                                          H[:, :n], K[:n], r_cov, info))
        h_full = np.hstack([H, np.zeros((k, total - lay.size))])
    ikh = np.eye(total) - k_full @ h_full
    center = ms.center + k_full @ (z - fit.h0[0])
    terms = [ikh @ t for t in ms.terms]
    if bias_root is not None:
        terms.append(k_full @ bias_root)           # the ball E(0, R_s) through K
    if remainder is not None:
        terms += _segments(k_full, remainder)      # the box |ε_k| ≤ r_k, one segment each
    cov = joseph(state.cov[None], K[None], H[None], r_cov[None])[0]
    new = Ellipsotope._new(center, ikh @ ms.generators, terms)
    return (StructuredState(_fold(new, state, window, fold), 0.5 * (cov + cov.T),
                            state.persistent, state.learned, moments), K)
