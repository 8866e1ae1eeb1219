"""Batched affine fits over ellipsoids of means, and batched ellipsoid helpers.

One affine model ``f(z) ≈ b + J (z − ẑ)`` has to serve a whole ellipsoid
``E(ẑ, Z)``, so it is fitted by least squares to values (and, optionally, exact
Jacobians) at points on the principal semi-axes, for ``B`` ellipsoids at once.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .ellipsoid import RANK_RTOL
from .errors import BatchError, DimensionError, InvalidTypeError
from .model import Model
from .validation import as_float_array, as_int, as_real


class AxisPoints(NamedTuple):
    """Sample points on the principal semi-axes of ``B`` ellipsoids ``E(ẑ_b, Z_b)``.

    Point 0 is the centre; point ``1 + 2 m i + j`` lies at ``ẑ + t_j sᵢ vᵢ`` with
    ``t = (1/m, …, 1, −1/m, …, −1)`` (the layout of :meth:`Ellipsoid.axis_points`).
    """

    points: np.ndarray
    """``(B, N, nz)`` with ``N = 1 + 2 m nz``."""
    axes: np.ndarray
    """``(B, nz, nz)`` unit principal directions ``vᵢ`` as columns."""
    semi_axes: np.ndarray
    """``(B, nz)`` lengths ``sᵢ`` (exact zeros for degenerate directions)."""
    steps: np.ndarray
    """``(2m,)`` the signed fractions ``t``."""


def eig_batch(shapes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (clipped, tiny ones zeroed as in :class:`Ellipsoid`) and vectors."""
    val, vec = np.linalg.eigh(0.5 * (shapes + np.swapaxes(shapes, -1, -2)))
    val = np.clip(val, 0.0, None)
    cut = RANK_RTOL * val[..., -1:]
    return np.where(val > cut, val, 0.0), vec


def axis_points_batch(centers: np.ndarray, shapes: np.ndarray, m: int) -> AxisPoints:
    """Centre plus ``±(k/m) sᵢ vᵢ``, ``k = 1..m``, for every principal axis of every set."""
    val, vec = eig_batch(shapes)
    semi = np.sqrt(val)
    frac = np.arange(1, m + 1) / m
    steps = np.concatenate([frac, -frac])
    # offsets[b, i, j, :] = t_j s_i v_i
    offsets = (steps[None, None, :, None] * (semi[:, :, None] * np.swapaxes(vec, 1, 2))
               [:, :, None, :])
    bsz, nz = centers.shape
    pts = centers[:, None, :] + offsets.reshape(bsz, -1, nz)
    return AxisPoints(np.concatenate([centers[:, None, :], pts], axis=1), vec, semi, steps)


def fit_affine(samples: AxisPoints, values: np.ndarray, jacobians: np.ndarray,
               jacobian_weight: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares affine fit ``f(z) ≈ b + J (z − ẑ)`` for each of ``B`` sets.

    Parameters
    ----------
    samples : AxisPoints
        The ``N`` sample points of each set.
    values : ndarray, shape (B, N, k)
        ``f`` at the sample points.
    jacobians : ndarray, shape (B, N, k, nz)
        Exact ``∂f/∂z`` at the sample points. With ``jacobian_weight = 0`` only the
        centre's is used, so ``(B, 1, k, nz)`` suffices (see Notes).
    jacobian_weight : float
        ``ω ≥ 0``, the weight of the Jacobian rows.

    Returns
    -------
    b : ndarray, shape (B, k)
    J : ndarray, shape (B, k, nz)
    residual : ndarray, shape (B,)
        ``max_j ‖f(z_j) − b − J (z_j − ẑ)‖`` over the sample points.

    Notes
    -----
    The fit minimizes, over the points ``z_j`` that are distinct (points on a
    zero-length axis are copies of the centre and are dropped),

        Σ_j ‖f(z_j) − b − J (z_j − ẑ)‖² / σ²  +  ω² Σ_j ‖J − ∂f/∂z(z_j)‖²_F ,

    with ``σ`` the largest semi-axis. Dividing the value rows by ``σ`` turns them into
    difference quotients with the units of the Jacobian rows, so the weighting does
    not change when the set is scaled or the units of ``f`` change. The sample
    points are symmetric and lie on orthogonal axes, so the normal equations are
    diagonal in the axis coordinates and the solution is closed-form:
    ``b = mean_j f(z_j)`` and, for ``gᵢ = J vᵢ``,

        gᵢ = [ (sᵢ/σ²) Σ_t t f(ẑ + t sᵢ vᵢ) + ω² Σ_j ∂f/∂z(z_j) vᵢ ] / [ sᵢ² Σ t²/σ² + ω² N ].

    Along a zero-length axis only the Jacobian rows remain, so ``gᵢ`` is the mean
    exact derivative: the fit is well posed for any rank. With ``ω = 0`` those
    directions take the limit ``ω → 0⁺``, the exact derivative at the centre
    (all distinct points are the centre along such an axis).
    """
    pts, vec, semi, steps = samples
    bsz = pts.shape[0]
    nz = semi.shape[1]
    two_m = steps.size
    active = semi > 0.0                                          # (B, nz)
    # weight of each sample point: the centre and points on non-zero axes
    mask = np.concatenate([np.ones((bsz, 1)), np.repeat(active, two_m, axis=1)], axis=1)
    count = mask.sum(axis=1)                                     # (B,)
    b = np.einsum("bj,bjk->bk", mask, values) / count[:, None]
    sigma = semi.max(axis=1)
    sigma = np.where(sigma > 0.0, sigma, 1.0)
    # Σ_t t f(ẑ + t sᵢ vᵢ) per axis: (B, nz, k)
    axis_vals = values[:, 1:, :].reshape(bsz, nz, two_m, -1)
    moment = np.einsum("t,bitk->bik", steps, axis_vals)
    sum_t2 = float(steps @ steps)
    value_num = (semi / sigma[:, None] ** 2)[:, :, None] * moment   # (B, nz, k)
    value_den = semi**2 * sum_t2 / sigma[:, None] ** 2               # (B, nz)
    if jacobian_weight > 0.0:
        w2 = jacobian_weight**2
        jac_mean = np.einsum("bj,bjkz->bkz", mask, jacobians)        # Σ_j over kept points
        jac_axes = np.einsum("bkz,bzi->bik", jac_mean, vec)          # (B, nz, k)
        g = (value_num + w2 * jac_axes) / (value_den + w2 * count[:, None])[:, :, None]
    else:
        centre_axes = np.einsum("bkz,bzi->bik", jacobians[:, 0], vec)
        safe = np.where(active, value_den, 1.0)[:, :, None]
        g = np.where(active[:, :, None], value_num / safe, centre_axes)
    jac = np.einsum("bik,bzi->bkz", g, vec)                          # J = G Vᵀ
    resid = affine_errors(b, jac, pts, values)
    residual = np.max(np.linalg.norm(resid, axis=2) * mask, axis=1)
    return b, jac, residual


def affine_errors(b: np.ndarray, jac: np.ndarray, points: np.ndarray,
                  values: np.ndarray) -> np.ndarray:
    """``ε(z_j) = f(z_j) − b − J (z_j − ẑ)`` for every point, with ``ẑ = points[:, 0]``.

    Parameters
    ----------
    b : ndarray, shape (B, k)
    jac : ndarray, shape (B, k, nz)
    points : ndarray, shape (B, P, nz)
        Point 0 of each batch is the expansion point ``ẑ``.
    values : ndarray, shape (B, P, k)
        ``f`` at the points.

    Returns
    -------
    ndarray, shape (B, P, k)
    """
    return values - b[:, None, :] - np.einsum("bkz,bjz->bjk", jac, points - points[:, :1, :])


def sandwich(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Batched symmetric ``A X Aᵀ`` (``x`` may be one matrix shared by all)."""
    out = a @ x @ np.swapaxes(a, -1, -2)
    return 0.5 * (out + np.swapaxes(out, -1, -2))


def minkowski_trace_batch(shape1: np.ndarray, shape2: np.ndarray) -> np.ndarray:
    """Batched outer Minkowski sum with the trace-optimal ``p = √tr X₁ / √tr X₂``.

    ``(1 + 1/p) X₁ + (1 + p) X₂``; the exact ``X₁ + X₂`` where a summand is zero
    (as :func:`setnmpc.minkowski_sum`).
    """
    t1 = np.sqrt(np.trace(shape1, axis1=-2, axis2=-1))
    t2 = np.sqrt(np.trace(shape2, axis1=-2, axis2=-1))
    both = (t1 > 0.0) & (t2 > 0.0)
    p = np.where(both, t1 / np.where(both, t2, 1.0), 1.0)
    f1 = np.where(both, 1.0 + 1.0 / p, 1.0)[..., None, None]
    f2 = np.where(both, 1.0 + p, 1.0)[..., None, None]
    return f1 * shape1 + f2 * shape2


def check_psd_batch(mats: np.ndarray, name: str, rtol: float = 1e-8) -> np.ndarray:
    """Symmetrize; raise :class:`~setnmpc.errors.BatchError` at the first bad batch index.

    A matrix is rejected when it holds NaN/inf or has an eigenvalue below
    ``−rtol · max |entry|`` (relative: small matrices get no absolute slack).
    """
    finite = np.all(np.isfinite(mats), axis=(-2, -1))
    if not np.all(finite):
        idx = int(np.flatnonzero(~finite)[0])
        raise BatchError(f"{name} at batch index {idx} is not finite", batch_index=idx,
                         argument=name)
    sym = 0.5 * (mats + np.swapaxes(mats, -1, -2))
    scale = np.max(np.abs(sym), axis=(-2, -1))        # relative: no absolute floor
    low = np.linalg.eigvalsh(sym)[..., 0]
    bad = low < -rtol * scale
    if np.any(bad):
        idx = int(np.flatnonzero(bad)[0])
        raise BatchError(f"{name} at batch index {idx} is not positive semi-definite "
                         f"(smallest eigenvalue {low[idx]:.3g})", batch_index=idx, argument=name)
    return sym


def check_finite_batch(arr: np.ndarray, name: str) -> np.ndarray:
    """Raise :class:`~setnmpc.errors.BatchError` at the first batch index holding NaN/inf."""
    if arr.size == 0:  # an empty batch (or items of size 0): nothing to check
        return arr
    finite = np.all(np.isfinite(arr.reshape(arr.shape[0], -1)), axis=1)
    if not np.all(finite):
        idx = int(np.flatnonzero(~finite)[0])
        raise BatchError(f"{name} at batch index {idx} is not finite", batch_index=idx,
                         argument=name)
    return arr


def check_model(model: object) -> Model:
    """Raise :class:`~setnmpc.errors.InvalidTypeError` unless ``model`` is a :class:`Model`."""
    if not isinstance(model, Model):
        raise InvalidTypeError(f"model must be a setnmpc.Model, got {type(model).__name__}",
                               argument="model")
    return model


def check_batch_sets(centers: object, shapes: object, covs: object, n: int
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate batched sets: centres ``(B, n)``, shapes and covariances ``(B, n, n)``.

    Shapes and covariances must be finite, symmetric and PSD relative to each
    matrix's own largest entry (no absolute floor, which would pass anything
    small); they are returned symmetrized.
    """
    c = as_float_array(centers, "centers")
    if c.ndim != 2 or c.shape[1] != n:
        raise DimensionError(f"centers must have shape (B, {n}), got {c.shape}",
                             argument="centers")
    out = [check_finite_batch(c, "centers")]
    for name, value in (("shapes", shapes), ("covs", covs)):
        arr = as_float_array(value, name)
        if arr.shape != (c.shape[0], n, n):
            raise DimensionError(f"{name} must have shape ({c.shape[0]}, {n}, {n}), "
                                 f"got {arr.shape}", argument=name)
        arr = check_finite_batch(arr, name)
        if len(arr):
            scale = np.max(np.abs(arr), axis=(1, 2))
            asym = np.max(np.abs(arr - np.swapaxes(arr, 1, 2)), axis=(1, 2))
            bad = asym > 1e-8 * scale
            if np.any(bad):
                idx = int(np.flatnonzero(bad)[0])
                raise BatchError(f"{name} at batch index {idx} is not symmetric "
                                 f"(asymmetry {asym[idx]:.3g} of entries up to "
                                 f"{scale[idx]:.3g})", batch_index=idx, argument=name)
            arr = check_psd_batch(arr, name)
        out.append(arr)
    return out[0], out[1], out[2]


def check_fit_options(points_per_axis: object, jacobian_weight: object) -> tuple[int, float]:
    """Validate ``m >= 1`` (an integer, not a float) and the Jacobian weight ``ω >= 0``."""
    m = as_int(points_per_axis, "points_per_axis", minimum=1)
    return m, as_real(jacobian_weight, "jacobian_weight", minimum=0.0)
