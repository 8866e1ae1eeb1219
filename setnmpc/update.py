"""Measurement update of sets of densities, ``z = h(x) + v``, ``v ~ N(0, R)``.

``h`` is linearized over the whole set of means, ``h ≈ h₀ + H (x − c)``, with the
same least-squares fit as the prediction. For one gain ``K`` every member's
posterior mean is affine in its prior mean, ``m' = m + K (z − h₀ − H (m − c))``,
so the posterior set of means is exact for the linearized model:

    c' = c + K (z − h₀),   X' = (I − KH) X (I − KH)ᵀ,
    C' = (I − KH) C (I − KH)ᵀ + K R Kᵀ          (Joseph form, valid for any K).

The shapes and covariances do not depend on the measured value ``z``, which only
shifts the centre; the planner uses that to predict updates before measuring.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .densities import GaussianSet
from .ellipsoid import Ellipsoid
from .errors import BatchError, DimensionError, InvalidInputError, InvalidTypeError, SetnmpcError
from .linearization import (
    AxisPoints,
    axis_points_batch,
    check_batch_sets,
    check_finite_batch,
    check_fit_options,
    check_model,
    check_psd_batch,
    fit_affine,
    minkowski_trace_batch,
    sandwich,
)
from .model import Model
from .prediction._api import _check_set
from .remainder import box_shape, linearization_bounds
from .validation import as_bool, as_float_array, as_psd, as_real, as_vector, check_finite

Gain = Literal["kalman", "combined"]


class BatchUpdate(NamedTuple):
    """Posterior of ``B`` sets of densities and its diagnostics (see :func:`update_batch`)."""

    centers: np.ndarray
    """``(B, n)`` posterior centres ``c'`` (the prior centres when ``z`` is None)."""
    shapes: np.ndarray
    """``(B, n, n)`` posterior mean-set shapes ``X'``."""
    covs: np.ndarray
    """``(B, n, n)`` posterior covariances ``C'``."""
    gains: np.ndarray
    """``(B, n, k)`` the gains ``K``."""
    H: np.ndarray
    """``(B, k, n)`` the fitted measurement matrices."""
    h0: np.ndarray
    """``(B, k)`` the fitted measurement at the centre."""
    residuals: np.ndarray
    """``(B,)`` the largest fit residual of ``h`` over the sample points."""
    remainders: np.ndarray | None = None
    """``(B, k)`` componentwise bounds of the linearization error of ``h`` over the
    mean set (only with ``inflate=True``; see ``setnmpc.remainder``)."""

    def state_set(self, index: int = 0) -> GaussianSet:
        """The posterior set of densities ``(E(c', X'), C')`` of one batch item.

        Parameters
        ----------
        index : int
            The batch item (default the first).

        Returns
        -------
        GaussianSet
            Built from ``centers[index]``, ``shapes[index]`` and ``covs[index]``.
        """
        return GaussianSet(Ellipsoid(self.centers[index], self.shapes[index]),
                           self.covs[index])


def measurement_names(model: Model, measurement: str | Sequence[str] | None) -> list[str]:
    """The measurement names to stack (``None``: the model's only measurement)."""
    if measurement is None:
        if len(model.measurement_names) != 1:
            raise InvalidInputError("measurement is required: this model has measurements "
                                    f"{list(model.measurement_names) or 'none'}",
                                    argument='measurement')
        return list(model.measurement_names)
    names = ([measurement] if isinstance(measurement, str) or not isinstance(measurement, Sequence)
             else list(measurement))
    if not names:
        raise InvalidInputError("measurement must name at least one measurement (or row), got "
                                f"{measurement!r}; the model has "
                                f"{list(model.measurement_names)}", argument='measurement')
    for name in names:
        if not isinstance(name, str):
            # a float row index (1.5, or 1.0 among integers) would be truncated
            raise InvalidTypeError("measurement must be a name, a sequence of names or "
                                   f"integer row indices, got {measurement!r}",
                                   argument="measurement")
        if name not in model.measurement_names:
            raise InvalidInputError(f"measurement {name!r} is not one of the model's "
                                    f"{list(model.measurement_names)}", argument='measurement')
    return names


Measurement = str | Sequence[str] | int | Sequence[int] | None


def measurement_rows(model: Model, measurement: Measurement
                     ) -> tuple[list[str], np.ndarray | None, int]:
    """Resolve names or row indices: ``(names to evaluate, rows to keep or None, k)``.

    Integers index the rows of all of the model's measurements stacked in order.
    """
    is_int = isinstance(measurement, (int, np.integer)) and not isinstance(measurement, bool)
    if not is_int and isinstance(measurement, Sequence) and not isinstance(measurement, str):
        items = list(measurement)
        is_int = bool(items) and all(isinstance(i, (int, np.integer)) and not isinstance(i, bool)
                                     for i in items)
    if not is_int:
        names = measurement_names(model, measurement)  # type: ignore[arg-type]
        return names, None, sum(model.measurement_dim(name) for name in names)
    names = list(model.measurement_names)
    total = sum(model.measurement_dim(name) for name in names)
    rows = np.atleast_1d(np.asarray(measurement, dtype=int))
    if np.any(rows < 0) or np.any(rows >= total):
        raise InvalidInputError(f"measurement row indices must lie in 0..{total - 1}, "
                                f"got {rows.tolist()}", argument='measurement')
    return names, rows, rows.size


def gain_matrix(cov: np.ndarray, H: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Batched ``K = P Hᵀ (H P Hᵀ + R)⁻¹``; ``ValueError`` if the innovation is singular."""
    innovation = sandwich(H, cov) + R
    try:
        return np.swapaxes(np.linalg.solve(innovation, H @ cov), -1, -2)
    except np.linalg.LinAlgError as err:
        raise InvalidInputError("the innovation covariance H P Hᵀ + R is singular; "
                                "R must be positive definite on the measured directions") from err


def joseph(cov: np.ndarray, K: np.ndarray, H: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Joseph form ``(I − KH) C (I − KH)ᵀ + K R Kᵀ`` (batched)."""
    ikh = np.eye(cov.shape[-1]) - K @ H
    return sandwich(ikh, cov) + sandwich(K, R)


def update_batch(centers: ArrayLike, shapes: ArrayLike, covs: ArrayLike, model: Model,
                 measurement: Measurement, R: object, z: ArrayLike | None = None, *,
                 measurement_bias: object = None, gain: Gain = "kalman", lam: float = 1.0,
                 points_per_axis: int = 1, jacobian_weight: float = 1.0,
                 inflate: bool = True) -> BatchUpdate:
    """Measurement update of ``B`` sets of densities with one gain per set.

    Parameters
    ----------
    centers, shapes, covs : array_like, shapes (B, n), (B, n, n), (B, n, n)
        The prior sets ``(E(c, X), C)``.
    model : Model
        Provides ``h``.
    measurement : str, sequence of str, int, sequence of int or None
        The measurement name(s) of ``model``, stacked in this order (``None``:
        the model's only one), or row indices into all of its measurements stacked
        (e.g. a subset of landmarks).
    R : array_like, shape (k, k)
        Covariance of the measurement noise ``v`` (PSD).
    z : array_like, shape (B, k) or (k,), optional
        The measured values; ``None`` returns the prior centres (the shapes and
        covariances do not depend on ``z``).
    measurement_bias : array_like, shape (k, k), optional
        ``R_s``: a bounded measurement bias ``e ∈ E(0, R_s)`` adds ``⊕ K R_s Kᵀ`` to ``X'``.
    gain : {"kalman", "combined"}
        ``"kalman"``: ``K = C Hᵀ (H C Hᵀ + R)⁻¹``. ``"combined"``: the minimizer of
        ``C' + λ X'``: ``K = P Hᵀ (H P Hᵀ + R)⁻¹`` with ``P = C + λ X`` when there is
        no bounded measurement error; with one (``R_s`` and/or the linearization
        error of ``inflate``) the gain that also accounts for the outer sum, see Notes.
    lam : float
        ``λ ≥ 0`` of the combined gain.
    points_per_axis, jacobian_weight : int, float
        The fit of ``h`` over the mean set (as in :func:`setnmpc.predict_batch`).
    inflate : bool
        Treat the linearization error of ``h`` over the mean set as a bounded
        measurement error: its componentwise bounds ``|ε_k| ≤ r_k``
        (``setnmpc.remainder.linearization_bounds``) give
        ``R_ε = diag(r_k Σ_j r_j)``, which joins ``R_s`` (outer sum) both in
        ``⊕ K R_s Kᵀ`` and in the combined gain. The members' nonlinear posterior
        means then stay in the set, and the combined gain trusts a measurement less
        the less linear ``h`` is over the set. On by default, as in the filter.

    Returns
    -------
    BatchUpdate
        The posterior ``(centers, shapes, covs)`` and the update's diagnostics
        (``gains``, ``H``, ``h0``, ``residuals``, ``remainders``); for ``B = 0``
        (no set) every field has a batch size of 0.

    Raises
    ------
    TypeError, ValueError
        On bad arguments (non-PSD ``R``, wrong sizes, NaN, an empty list of
        measurements: ``argument="measurement"``); ``ValueError`` naming the batch
        index when a result is not finite or not PSD.

    Notes
    -----
    Without bounded measurement errors the objective ``C' + λ X'`` is a quadratic in
    ``K`` with the closed-form Loewner-minimizer above
    (``∂/∂K = 0 ⇔ K (H P Hᵀ + R) = P Hᵀ``). With a bounded error ``R_e`` (``R_s`` ⊕ the
    linearization box) the enclosure is an outer sum
    ``X' = (1 + 1/p)(I−KH)X(I−KH)ᵀ + (1 + p) K R_e Kᵀ``; for each ``p`` of a grid the
    minimizer is the gain of ``P_p = C + λ(1 + 1/p)X`` and ``R + λ(1 + p)R_e``, and the
    candidate (or ``K = 0``) with the smallest unit-free size is kept
    (``_outer_aware_gain``).
    """
    mdl = check_model(model)
    names, rows, k = measurement_rows(mdl, measurement)
    n = mdl.nx
    c, x_shape, cov = check_batch_sets(centers, shapes, covs, n)
    bsz = c.shape[0]
    r_cov = as_psd(R, "R", k)
    r_bias = None if measurement_bias is None else as_psd(measurement_bias,
                                                          "measurement_bias", k)
    if gain not in ("kalman", "combined"):
        raise InvalidInputError(f"gain must be 'kalman' or 'combined', got {gain!r}",
                                argument="gain")
    lam_val = as_real(lam, "lam", minimum=0.0)
    as_bool(inflate, "inflate")
    m, weight = check_fit_options(points_per_axis, jacobian_weight)
    z_arr = None
    if z is not None:
        z_arr = check_finite(as_float_array(z, "z"), "z")
        z_arr = z_arr.reshape(1, -1) if z_arr.ndim <= 1 else z_arr
        if z_arr.ndim != 2 or z_arr.shape[1] != k or z_arr.shape[0] not in (1, bsz):
            raise DimensionError(f"z must have shape ({bsz}, {k}) or ({k},), got {np.shape(z)}",
                                 argument="z")
    if bsz == 0:  # no set: an empty posterior (as the distances' empty batches)
        return BatchUpdate(np.zeros((0, n)), np.zeros((0, n, n)), np.zeros((0, n, n)),
                           np.zeros((0, n, k)), np.zeros((0, k, n)), np.zeros((0, k)),
                           np.zeros(0), np.zeros((0, k)) if inflate else None)
    return _update_batch(c, x_shape, cov, mdl, names, rows, r_cov, r_bias, z_arr, gain,
                         lam_val, m, weight, bool(inflate))


def _update_batch(c: np.ndarray, x_shape: np.ndarray, cov: np.ndarray, mdl: Model,
                  names: list[str], rows: np.ndarray | None, r_cov: np.ndarray,
                  r_bias: np.ndarray | None, z_arr: np.ndarray | None, gain: Gain,
                  lam_val: float, m: int, weight: float, inflate: bool) -> BatchUpdate:
    """The kernel of :func:`update_batch`: it trusts its arguments (no input validation).

    For callers whose data the library validated once where it entered (the
    planner's scheduled updates): the sets as :func:`update_batch` checks them,
    ``names, rows`` from :func:`measurement_rows`, ``r_cov``/``r_bias`` the checked
    ``(k, k)`` covariances, ``z_arr`` ``(1 or B, k)`` or ``None``. The results are
    checked as in :func:`update_batch`.

    Parameters
    ----------
    c, x_shape, cov : numpy.ndarray
        The prior sets, ``(B, n)``, ``(B, n, n)``, ``(B, n, n)``.
    mdl : Model
        Provides ``h``.
    names : list of str
        The measurement names, stacked.
    rows : numpy.ndarray or None
        Row indices into them, or ``None`` for all rows.
    r_cov : numpy.ndarray, shape (k, k)
        ``R``.
    r_bias : numpy.ndarray, shape (k, k), or None
        ``R_s``.
    z_arr : numpy.ndarray or None
        The measured values.
    gain : {"kalman", "combined"}
        The gain.
    lam_val : float
        ``λ ≥ 0``.
    m : int
        Points per semi-axis.
    weight : float
        ``ω``.
    inflate : bool
        Bound the linearization error of ``h`` (see :func:`update_batch`).

    Returns
    -------
    BatchUpdate
        As :func:`update_batch`.

    Raises
    ------
    BatchError
        Naming the batch index of a posterior set that is not finite or not PSD, or
        (``argument="measurement"``) of a set over which the measurement has no
        affine model: ``h`` or ``∂h/∂x`` is not finite at one of its points.
    """
    bsz, n = c.shape
    k = r_cov.shape[0]
    samples = axis_points_batch(c, x_shape, m)
    n_pts = samples.points.shape[1]
    values, jac = _measure(mdl, names, rows, samples.points.reshape(-1, n))
    values, jac = values.reshape(bsz, n_pts, k), jac.reshape(bsz, n_pts, k, n)
    h0, H, residual = fit_affine(samples, values, jac, weight)
    try:
        return _posterior_update(c, x_shape, cov, mdl, names, rows, r_cov, r_bias, z_arr, gain,
                                 lam_val, inflate, samples, values, jac, h0, H, residual)
    except (np.linalg.LinAlgError, SetnmpcError):
        # only once it failed (no check on the hot path): is the affine model itself
        # not finite (h or ∂h/∂x NaN on the set, a range at its landmark)? Say so.
        singular = ~(np.isfinite(H).all(axis=(1, 2)) & np.isfinite(h0).all(axis=1))
        if not singular.any():
            raise
        idx = int(np.flatnonzero(singular)[0])
        raise BatchError(f"measurement {' + '.join(names)} cannot be linearized over the set at "
                         f"batch index {idx}: h or its Jacobian is not finite at a point of "
                         "the mean set (singular geometry, e.g. a range measured at its "
                         "landmark)", batch_index=idx, argument="measurement") from None


def _posterior_update(c: np.ndarray, x_shape: np.ndarray, cov: np.ndarray, mdl: Model,
                      names: list[str], rows: np.ndarray | None, r_cov: np.ndarray,
                      r_bias: np.ndarray | None, z_arr: np.ndarray | None, gain: Gain,
                      lam_val: float, inflate: bool, samples: AxisPoints, values: np.ndarray,
                      jac: np.ndarray, h0: np.ndarray, H: np.ndarray, residual: np.ndarray
                      ) -> BatchUpdate:
    """The rest of :func:`_update_batch` from the fitted ``h0``, ``H``: gain and posterior."""
    bsz, k = c.shape[0], r_cov.shape[0]
    # Bounded errors in measurement space: the measurement bias and, with ``inflate``,
    # the linearization error of h over the mean set (a box, see setnmpc.remainder).
    bounds = None
    r_err = None if r_bias is None else np.broadcast_to(r_bias, (bsz, k, k))
    if inflate:
        bounds = linearization_bounds(samples, values, jac, h0, H,
                                      lambda p: _measure(mdl, names, rows, p)[0])
        lin = box_shape(bounds)
        r_err = lin if r_err is None else minkowski_trace_batch(r_err, lin)
    if gain == "combined" and r_err is not None:
        K, cov_post, shape_post = _outer_aware_gain(cov, x_shape, H, r_cov, r_err,
                                                    lam_val)
    else:
        K = (gain_matrix(cov, H, r_cov) if gain == "kalman"
             else gain_matrix(cov + lam_val * x_shape, H, r_cov))
        cov_post, shape_post = _posterior(cov, x_shape, K, H, r_cov, r_err)
    centers_post = c if z_arr is None else c + np.einsum("bnk,bk->bn", K, z_arr - h0)
    return BatchUpdate(check_finite_batch(centers_post, "posterior centre"),
                       check_psd_batch(shape_post, "posterior mean-set shape"),
                       check_psd_batch(cov_post, "posterior covariance"),
                       K, H, h0, residual, bounds)


def _posterior(cov: np.ndarray, x_shape: np.ndarray, K: np.ndarray, H: np.ndarray,
               r_cov: np.ndarray, r_err: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray]:
    """``C' = (I−KH) C (I−KH)ᵀ + K R Kᵀ`` and ``X' = (I−KH) X (I−KH)ᵀ [⊕ K R_e Kᵀ]``."""
    ikh = np.eye(cov.shape[-1]) - K @ H
    shape_post = sandwich(ikh, x_shape)
    if r_err is not None:
        shape_post = minkowski_trace_batch(shape_post, sandwich(K, r_err))
    return joseph(cov, K, H, r_cov), shape_post


#: Values of ``p`` the combined gain tries for the outer sum ``X' ⊕ K R_e Kᵀ``.
OUTER_SUM_P = np.logspace(-2.0, 4.0, 13)


def _outer_aware_gain(cov: np.ndarray, x_shape: np.ndarray, H: np.ndarray, r_cov: np.ndarray,
                      r_err: np.ndarray, lam: float
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The combined gain for bounded measurement errors, with the outer sum in the objective.

    For a fixed ``p > 0`` the enclosure of the posterior mean set is
    ``X'_p = (1 + 1/p) (I−KH) X (I−KH)ᵀ + (1 + p) K R_e Kᵀ``, so
    ``C' + λ X'_p`` is a quadratic in ``K`` whose Loewner-minimizer is the gain of
    the prior ``P_p = C + λ (1 + 1/p) X`` with measurement covariance
    ``R + λ (1 + p) R_e``. Of the gains for :data:`OUTER_SUM_P` and ``K = 0``
    (ignoring the measurement, always valid) the one with the smallest unit-free size
    ``tr((C + λX)⁺ (C' + λ X'))`` is kept. Accounting for the factor ``1 + p`` is what
    stops a strongly nonlinear ``h`` (large ``R_e``) from inflating the set through
    the update: the gain then shrinks instead (``docs/filter_stability.md``).
    """
    weight = np.linalg.pinv(cov + lam * x_shape, hermitian=True)
    bsz, n = cov.shape[0], cov.shape[-1]
    best_k = np.zeros((bsz, n, H.shape[1]))
    best_c, best_x = cov, x_shape
    best = np.einsum("bij,bji->b", weight, cov + lam * x_shape)
    for p in OUTER_SUM_P:
        K = gain_matrix(cov + lam * (1.0 + 1.0 / p) * x_shape, H,
                        r_cov + lam * (1.0 + p) * r_err)
        ikh = np.eye(n) - K @ H
        x_try = (1.0 + 1.0 / p) * sandwich(ikh, x_shape) + (1.0 + p) * sandwich(K, r_err)
        c_try = joseph(cov, K, H, r_cov)
        size = np.einsum("bij,bji->b", weight, c_try + lam * x_try)
        better = (size < best)[:, None, None]
        best_k = np.where(better, K, best_k)
        best_c = np.where(better, c_try, best_c)
        best_x = np.where(better, x_try, best_x)
        best = np.minimum(size, best)
    return best_k, best_c, best_x


def _measure(model: Model, names: list[str], rows: np.ndarray | None,
             points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stacked ``h`` and ``∂h/∂x`` of ``names`` (rows selected) at ``(M, n)`` points."""
    evaluated = [model.measure_batch(points, name) for name in names]
    values = np.concatenate([v for v, _ in evaluated], axis=1)
    jac = np.concatenate([j for _, j in evaluated], axis=1)
    if rows is not None:
        values, jac = values[:, rows], jac[:, rows]
    return values, jac


def update(state_set: GaussianSet, model: Model, z: ArrayLike, measurement: Measurement,
           R: object, *,
           measurement_bias: object = None, gain: Gain = "kalman", lam: float = 1.0,
           points_per_axis: int = 1, jacobian_weight: float = 1.0,
           inflate: bool = True) -> GaussianSet:
    """Measurement update of one set of densities: :func:`update_batch` with ``B = 1``.

    Parameters
    ----------
    state_set : GaussianSet
        The prior set of densities (dimension ``model.nx``).
    model, z, measurement, R
        As :func:`update_batch`.
    measurement_bias, gain, lam, points_per_axis, jacobian_weight, inflate
        As :func:`update_batch`.

    Returns
    -------
    GaussianSet
        ``(E(c + K (z − h₀), (I−KH) X (I−KH)ᵀ [⊕ K R_s Kᵀ]), (I−KH) C (I−KH)ᵀ + K R Kᵀ)``.

    Raises
    ------
    InvalidTypeError
        If ``state_set`` is not a :class:`GaussianSet` or ``model`` not a :class:`Model`.
    DimensionError
        If ``state_set`` does not have the model's ``nx`` (``argument="state_set"``)
        or ``z`` the measurement's size.
    InvalidInputError
        For the other arguments, as :func:`update_batch`.
    """
    mdl = check_model(model)
    s = _check_set(state_set, mdl.nx)
    z_vec = as_vector(z, "z", measurement_rows(mdl, measurement)[2])
    out = update_batch(s.center[None], s.mean_set.shape[None], s.cov[None], mdl, measurement,
                       R, z_vec, measurement_bias=measurement_bias, gain=gain, lam=lam,
                       points_per_axis=points_per_axis, jacobian_weight=jacobian_weight,
                       inflate=inflate)
    return out.state_set(0)
