"""Outer ellipsoidal approximation of the Minkowski sum of two ellipsoids.

For any ``p > 0`` (Kurzhanski and Vályi [2]_; eq. 9 of Hekler et al. [1]_)

    E(c₁, X₁) ⊕ E(c₂, X₂) ⊆ E(c₁ + c₂, (1 + 1/p) X₁ + (1 + p) X₂).

The choice of ``p`` decides which measure of the enclosure is smallest.

References
----------
.. [1] A. Hekler, D. Lyons, B. Noack and U. D. Hanebeck, "Nonlinear model predictive
   control considering stochastic and systematic uncertainties with sets of
   densities", Proc. IEEE International Conference on Control Applications (CCA),
   2010.
.. [2] A. B. Kurzhanski and I. Vályi, *Ellipsoidal Calculus for Estimation and
   Control*, Birkhäuser, 1997.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from .ellipsoid import Ellipsoid
from .errors import InvalidInputError, InvalidTypeError
from .validation import as_positive, as_vector

Method = Literal["trace", "volume", "direction"]


def sum_shape(shape1: np.ndarray, shape2: np.ndarray, p: float) -> np.ndarray:
    """``X(p) = (1 + 1/p) X₁ + (1 + p) X₂`` (Hekler et al. 2010, eq. 9)."""
    return (1.0 + 1.0 / p) * shape1 + (1.0 + p) * shape2


def trace_optimal_p(shape1: np.ndarray, shape2: np.ndarray) -> float:
    """``p = √tr X₁ / √tr X₂`` minimises ``tr X(p)`` (Hekler et al. 2010, eq. 10).

    Then ``tr X(p) = (√tr X₁ + √tr X₂)²``.
    """
    return float(np.sqrt(np.trace(shape1)) / np.sqrt(np.trace(shape2)))


def direction_tight_p(shape1: np.ndarray, shape2: np.ndarray, direction: np.ndarray) -> float:
    """``p = √(ℓᵀX₁ℓ) / √(ℓᵀX₂ℓ)``: the support of ``X(p)`` along ``ℓ`` equals the true one.

    With it ``ℓᵀX(p)ℓ = (√(ℓᵀX₁ℓ) + √(ℓᵀX₂ℓ))²``, the squared support of the exact sum.
    """
    a = float(direction @ shape1 @ direction)
    b = float(direction @ shape2 @ direction)
    if a <= 0.0 or b <= 0.0:
        raise InvalidInputError(
                   "direction is orthogonal to the range of one summand's shape, so no finite p "
                   "is tight along it; pass p explicitly or pick another direction"
               , argument='direction')
    return float(np.sqrt(a) / np.sqrt(b))


def volume_optimal_p(shape1: np.ndarray, shape2: np.ndarray) -> float:
    """The ``p`` minimising ``log det X(p)`` on the joint range of ``X₁`` and ``X₂``.

    With ``λᵢ`` the generalized eigenvalues of ``(X₁, X₂)`` the stationarity
    condition of ``Σ log((1 + 1/p) λᵢ + 1 + p)`` is the 1-D root

        Σᵢ (p² − λᵢ) / (p + λᵢ) = 0,

    found by bracketing. When ``X₂`` is singular on the joint range the (convex)
    log-determinant is minimised directly over ``log p``.
    """
    joint = shape1 + shape2
    val, vec = np.linalg.eigh(joint)
    basis = vec[:, val > 1e-12 * max(val[-1], 1e-300)]
    x1 = basis.T @ shape1 @ basis
    x2 = basis.T @ shape2 @ basis
    e2 = np.linalg.eigvalsh(x2)
    if e2[0] > 1e-12 * e2[-1]:
        w = np.linalg.cholesky(x2)
        winv = np.linalg.inv(w)
        lam = np.clip(np.linalg.eigvalsh(winv @ x1 @ winv.T), 0.0, None)

        def stationarity(p: float) -> float:
            return float(np.sum((p * p - lam) / (p + lam)))

        hi = max(1.0, float(np.sqrt(lam.max())))
        lo = min(1.0, float(np.sqrt(max(lam.min(), 1e-300))))
        lo *= 0.5
        hi *= 2.0
        if stationarity(lo) >= 0.0:  # every λ is ~0: the sum is (nearly) X₂ itself
            return lo
        return float(brentq(stationarity, lo, hi, xtol=1e-14, rtol=1e-14))

    def logdet(t: float) -> float:
        sign, ld = np.linalg.slogdet(sum_shape(x1, x2, float(np.exp(t))))
        return ld if sign > 0 else np.inf

    res = minimize_scalar(logdet, bounds=(-40.0, 40.0), method="bounded",
                          options={"xatol": 1e-10})
    return float(np.exp(res.x))


def minkowski_sum(e1: Ellipsoid, e2: Ellipsoid, method: Method = "trace",
                  direction: object | None = None, p: float | None = None) -> Ellipsoid:
    """Outer ellipsoid of ``E(c₁, X₁) ⊕ E(c₂, X₂)``.

    Parameters
    ----------
    e1, e2 : Ellipsoid
        The summands, of equal dimension.
    method : {"trace", "volume", "direction"}
        How ``p`` is chosen when ``p`` is not given: minimal trace (eq. 10 of
        Hekler et al. 2010, the reference of :mod:`setnmpc`), minimal volume, or
        tight along ``direction``.
    direction : array_like, optional
        The direction ``ℓ`` for ``method="direction"``.
    p : float, optional
        Use this ``p > 0`` instead of choosing one.

    Returns
    -------
    Ellipsoid
        ``E(c₁ + c₂, (1 + 1/p) X₁ + (1 + p) X₂)``; the exact sum when a summand
        has zero shape.

    Raises
    ------
    TypeError
        If a summand is not an :class:`Ellipsoid`.
    ValueError
        On a dimension mismatch, an unknown method, a missing direction or ``p <= 0``.
    """
    for name, e in (("e1", e1), ("e2", e2)):
        if not isinstance(e, Ellipsoid):
            raise InvalidTypeError(f"{name} must be an Ellipsoid, got {type(e).__name__}",
                                   argument=name)
    if e1.dim != e2.dim:
        raise InvalidInputError(f"e1 and e2 must have the same dimension, got {e1.dim} and "
                                f"{e2.dim}",
                                argument='e1')
    if method not in ("trace", "volume", "direction"):
        raise InvalidInputError(f"method must be 'trace', 'volume' or 'direction', got {method!r}",
                                argument='method')
    if p is not None:
        p = as_positive(p, "p")
    center = e1.center + e2.center
    x1, x2 = e1.shape, e2.shape
    if p is None and (e1.trace == 0.0 or e2.trace == 0.0):
        return Ellipsoid(center, x1 + x2)
    if p is None:
        if method == "trace":
            p = trace_optimal_p(x1, x2)
        elif method == "volume":
            p = volume_optimal_p(x1, x2)
        else:
            if direction is None:
                raise InvalidInputError("method='direction' needs a direction")
            ell = as_vector(direction, "direction", e1.dim)
            if not np.any(ell):
                raise InvalidInputError("direction must be non-zero", argument='direction')
            p = direction_tight_p(x1, x2, ell)
    return Ellipsoid(center, sum_shape(x1, x2, p))
