"""Prediction of sets of densities through linear and nonlinear dynamics.

For ``x⁺ = A x + B_u u + B_w w + B_d d`` with ``w ~ N(0, C_w)`` and
``d ∈ E(d̂, D)`` every member ``N(m, C)`` maps to ``N(A m + B_u u + B_d d, C⁺)``,
so the predicted set is again a set of Gaussians with a common covariance.
Nonlinear dynamics ``x⁺ = a(x, u, w, d)`` are first fitted by one affine model over
the whole set of means (:mod:`setnmpc.linearization`), then predicted the same way.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ._kernel_map import PackedKernel, factor
from ._symbolic_prediction import factor_bias, mapped_prediction
from ._symbolic_remainder import InflatedPrediction, mapped_inflated, probe_directions
from ._validation import as_bool, as_float_array, as_matrix, as_psd, as_vector, check_finite
from .densities import GaussianSet
from .ellipsoid import Ellipsoid
from .errors import DimensionError, InvalidInputError, InvalidTypeError
from .linearization import (
    axis_points_batch,
    check_batch_sets,
    check_finite_batch,
    check_fit_options,
    check_model,
    check_psd_batch,
    eig_batch,
    fit_affine,
    minkowski_trace_batch,
    sandwich,
)
from .minkowski import Method, minkowski_sum
from .model import Model
from .remainder import box_shape, linearization_bounds


def _check_set(state_set: object) -> GaussianSet:
    if not isinstance(state_set, GaussianSet):
        raise InvalidTypeError(f"state_set must be a GaussianSet, got {type(state_set).__name__}",
                               argument='state_set')
    return state_set


def predict_linear(state_set: GaussianSet, A: object, B_u: object, u: object, B_w: object,
                   noise_cov: object, B_d: object, bias_set: Ellipsoid,
                   method: Method = "trace") -> GaussianSet:
    """Closed-form prediction of a set of densities through a linear system.

    Parameters
    ----------
    state_set : GaussianSet
        The current set ``(E(c, X), C)``.
    A : array_like, shape (n, n)
        State matrix.
    B_u : array_like, shape (n, m)
        Input matrix.
    u : array_like, shape (m,)
        The input.
    B_w : array_like, shape (n, q)
        Noise input matrix.
    noise_cov : array_like, shape (q, q)
        Covariance ``C_w`` of the zero-mean Gaussian noise ``w``.
    B_d : array_like, shape (n, r)
        Systematic-error input matrix.
    bias_set : Ellipsoid
        The set ``E(d̂, D)`` of the systematic error ``d`` (dimension ``r``).
    method : {"trace", "volume"}
        Which outer Minkowski sum bounds the mean set (default: the paper's trace).

    Returns
    -------
    GaussianSet
        ``C⁺ = A C Aᵀ + B_w C_w B_wᵀ``, ``c⁺ = A c + B_u u + B_d d̂`` and
        ``X⁺ = outer(A X Aᵀ ⊕ B_d D B_dᵀ)``. Only the Minkowski sum is approximate.

    Raises
    ------
    TypeError
        If ``state_set`` is not a :class:`GaussianSet` or ``bias_set`` not an
        :class:`Ellipsoid`, or a matrix or ``u`` is not an array of numbers.
    ValueError
        If a matrix does not have the shape above (``m`` is the length of ``u``,
        ``q`` the size of ``noise_cov``, ``r`` the dimension of ``bias_set``), a
        matrix or ``u`` holds NaN/inf, ``noise_cov`` is not square, symmetric and
        PSD, or ``method`` is neither ``"trace"`` nor ``"volume"``.
    """
    s = _check_set(state_set)
    n = s.dim
    a = as_matrix(A, "A", n, n)
    u_vec = as_vector(u, "u")
    b_u = as_matrix(B_u, "B_u", n, u_vec.size)
    c_w = as_psd(noise_cov, "noise_cov")
    b_w = as_matrix(B_w, "B_w", n, c_w.shape[0])
    if not isinstance(bias_set, Ellipsoid):
        raise InvalidTypeError(f"bias_set must be an Ellipsoid, got {type(bias_set).__name__}",
                               argument='bias_set')
    b_d = as_matrix(B_d, "B_d", n, bias_set.dim)
    if method not in ("trace", "volume"):
        raise InvalidInputError(f"method must be 'trace' or 'volume', got {method!r}",
                                argument='method')
    cov = a @ s.cov @ a.T + b_w @ c_w @ b_w.T
    mapped = s.mean_set.affine(a, b_u @ u_vec)
    bias = bias_set.affine(b_d)
    return GaussianSet(minkowski_sum(mapped, bias, method=method), 0.5 * (cov + cov.T))


class BatchPrediction(NamedTuple):
    """The nonlinear prediction of ``B`` sets of densities (see :func:`predict_batch`)."""

    centers: np.ndarray
    """``(B, n)`` predicted centres ``c⁺ = b``."""
    shapes: np.ndarray
    """``(B, n, n)`` predicted mean-set shapes ``X⁺``."""
    covs: np.ndarray
    """``(B, n, n)`` predicted covariances ``C⁺``."""
    residuals: np.ndarray
    """``(B,)`` largest fit residual ``max_j ‖a(z_j) − b − A(x_j − c) − B_d(d_j − d̂)‖``."""
    A: np.ndarray
    """``(B, n, n)`` fitted state matrices."""
    B_d: np.ndarray
    """``(B, n, nd)`` fitted systematic-error matrices."""
    B_w: np.ndarray
    """``(B, n, nw)`` noise matrices ``∂a/∂w`` at the centre."""
    remainders: np.ndarray | None = None
    """``(B, n)`` componentwise bounds ``r_k`` of the linearization error over the
    joint set (only with ``inflate=True``; see ``setnmpc.remainder``)."""

    def state_set(self, index: int = 0) -> GaussianSet:
        """The predicted set of densities ``(E(c⁺, X⁺), C⁺)`` of one batch item.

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


def predict_batch(centers: ArrayLike, shapes: ArrayLike, covs: ArrayLike, inputs: ArrayLike,
                  model: Model, noise_cov: object, bias_set: Ellipsoid, *, points_per_axis: int = 1,
                  jacobian_weight: float = 1.0, inflate: bool = True) -> BatchPrediction:
    """Nonlinear prediction of ``B`` sets of densities in one mapped CasADi call.

    Parameters
    ----------
    centers : array_like, shape (B, n)
        Centres ``c`` of the mean sets.
    shapes : array_like, shape (B, n, n)
        Shapes ``X`` of the mean sets (PSD, may be singular; checked for shape and
        NaN only, as the planner passes results of earlier calls).
    covs : array_like, shape (B, n, n)
        Covariances ``C`` (checked like ``shapes``).
    inputs : array_like, shape (B, nu) or (nu,)
        The input of each set (one vector is used for all).
    model : Model
        ``x⁺ = a(x, u, w, d)``.
    noise_cov : array_like, shape (nw, nw)
        ``C_w`` of the zero-mean Gaussian noise ``w``.
    bias_set : Ellipsoid
        ``E(d̂, D)``, the bound of the systematic error ``d``.
    points_per_axis : int
        ``m``, the points per principal semi-axis of the joint ellipsoid.
    jacobian_weight : float
        ``ω``: weight of the exact Jacobians in the fit (0 = values only).
    inflate : bool
        Also add the linearization error to ``X⁺``: the box of its componentwise
        bounds ``|ε_k| ≤ r_k`` (``setnmpc.remainder.linearization_bounds``),
        enclosed by ``E(0, diag(r_k Σ_j r_j))``, so that the predicted set holds
        ``a(x, u, 0, d)`` for every ``x`` in the mean set and ``d`` in the bound.
        On by default, as in :class:`setnmpc.SetOfDensitiesFilter`: without it the
        set is not an enclosure of the nonlinear prediction. The planner turns it
        off for speed (``PlanningProblem.inflate``).

    Returns
    -------
    BatchPrediction

    Raises
    ------
    TypeError, ValueError
        On bad arguments; ``ValueError`` naming the batch index when a result is
        not finite or not PSD.

    Notes
    -----
    The joint ellipsoid of ``(x, d)`` is ``E((c, d̂), blkdiag(X, D))``; ``a`` is
    evaluated with ``w = 0`` at its axis points and fitted as
    ``a ≈ b + A (x − c) + B_d (d − d̂)`` (``setnmpc.linearization.fit_affine``).
    With ``B_w = ∂a/∂w`` at the centre:

        c⁺ = b,   C⁺ = A C Aᵀ + B_w C_w B_wᵀ,
        X⁺ = outer(A X Aᵀ ⊕ B_d D B_dᵀ) [⊕ E(0, diag(r_k Σ_j r_j))],

    each outer sum with the trace-optimal ``p`` (exact when a summand is zero).
    """
    mdl = check_model(model)
    n = mdl.nx
    c, x_shape, cov = check_batch_sets(centers, shapes, covs, n)
    bsz = c.shape[0]
    u = as_float_array(inputs, "inputs")
    u = u.reshape(1, -1) if u.ndim <= 1 else u
    if u.ndim != 2 or u.shape[1] != mdl.nu or u.shape[0] not in (1, bsz):
        raise DimensionError(f"inputs must have shape ({bsz}, {mdl.nu}) or ({mdl.nu},), "
                             f"got {np.shape(inputs)}", argument="inputs")
    check_finite(u, "inputs")
    c_w, m, weight, infl = _check_options(mdl, noise_cov, bias_set, points_per_axis,
                                          jacobian_weight, inflate)
    return predict_trusted(c, x_shape, cov, u, mdl, c_w, bias_set, m, weight, infl)


def _check_options(mdl: Model, noise_cov: object, bias_set: object, points_per_axis: object,
                   jacobian_weight: object, inflate: object
                   ) -> tuple[np.ndarray, int, float, bool]:
    """The checked noise covariance and fit options of :func:`predict_batch`."""
    c_w = as_psd(noise_cov, "noise_cov", mdl.nw)
    if not isinstance(bias_set, Ellipsoid):
        raise InvalidTypeError(f"bias_set must be an Ellipsoid, got {type(bias_set).__name__}",
                               argument="bias_set")
    if bias_set.dim != mdl.nd:
        raise DimensionError(f"bias_set must have dimension {mdl.nd} (model.nd), "
                             f"got {bias_set.dim}", argument="bias_set")
    m, weight = check_fit_options(points_per_axis, jacobian_weight)
    return c_w, m, weight, as_bool(inflate, "inflate")


def predict_trusted(c: np.ndarray, x_shape: np.ndarray, cov: np.ndarray, u: np.ndarray,
                    mdl: Model, c_w: np.ndarray, bias_set: Ellipsoid, m: int, weight: float,
                    inflate: bool) -> BatchPrediction:
    """:func:`predict_batch` on arguments it has already checked (no input validation).

    For callers whose data the library validated once where it entered (the
    planner's batched path, the filter): ``c (B, n)``; ``x_shape``, ``cov``
    ``(B, n, n)`` symmetric PSD; ``u (1 or B, nu)`` finite; ``c_w`` the checked noise
    covariance; ``m ≥ 1``, ``weight ≥ 0``.

    Models with an SX form run the CasADi functions of
    ``setnmpc._symbolic_prediction`` (``inflate=False``) and
    ``setnmpc._symbolic_remainder`` (``inflate=True``), whose results are checked
    finite (their shapes are PSD by construction: sandwiches and positively weighted
    sums of PSD matrices); other models run the numpy path, which checks finite and
    PSD. Both compute the same numbers (``tests/test_symbolic_prediction.py``).

    Parameters
    ----------
    c, x_shape, cov : numpy.ndarray
        The sets, as :func:`predict_batch` returns them from its checks.
    u : numpy.ndarray, shape (1, nu) or (B, nu)
        The inputs.
    mdl : Model
        The dynamics.
    c_w : numpy.ndarray, shape (nw, nw)
        ``C_w``.
    bias_set : Ellipsoid
        ``E(d̂, D)`` of dimension ``mdl.nd``.
    m : int
        Points per semi-axis.
    weight : float
        ``ω``.
    inflate : bool
        Add the linearization error (see :func:`predict_batch`).

    Returns
    -------
    BatchPrediction
        As :func:`predict_batch`.

    Raises
    ------
    BatchError
        Naming the batch index of a predicted set that is not finite (or, on the
        numpy path, not PSD).
    """
    if not inflate:
        kernel = mapped_prediction(mdl, m, weight)
        if kernel is not None:
            return _predict_symbolic(kernel, c, x_shape, cov, u, mdl, c_w, bias_set)
    else:
        parts = mapped_inflated(mdl, m, weight)
        if parts is not None:
            return _predict_inflated(parts, c, x_shape, cov, u, mdl, c_w, bias_set)
    return _predict_numpy(c, x_shape, cov, u, mdl, c_w, bias_set, m, weight, inflate)


def _predict_inflated(parts: InflatedPrediction, c: np.ndarray, x_shape: np.ndarray,
                      cov: np.ndarray, u: np.ndarray, mdl: Model, c_w: np.ndarray,
                      bias_set: Ellipsoid) -> BatchPrediction:
    """:func:`predict_trusted` with ``inflate=True`` through ``setnmpc._symbolic_remainder``."""
    bsz = c.shape[0]
    n, nd = mdl.nx, mdl.nd
    nz = n + nd
    joint = np.zeros((bsz, nz, nz))
    joint[:, :n, :n] = x_shape
    joint[:, n:, n:] = bias_set.shape
    val, vec = eig_batch(joint)                 # the numpy path's basis (axis_points_batch)
    axes = np.swapaxes(vec, 1, 2).reshape(bsz, nz * nz)
    semi = np.sqrt(val)
    u_rows = np.broadcast_to(u, (bsz, mdl.nu))
    packed, outs = parts.first([c, x_shape.reshape(bsz, n * n), cov.reshape(bsz, n * n), axes,
                                semi, u_rows],
                               (bias_set.center, bias_set.shape.ravel(), c_w.ravel()))
    check_finite_batch(packed, "predicted set")
    b, cn, a_mat, b_d, b_w, resid = outs[:6]
    if parts.probes is None:
        xn, bounds = outs[6:8]
    else:
        pre, q, sampled, higher, jac, f0, slope = outs[6:]
        directions, lam = probe_directions(q.reshape(bsz, n, nz, nz))
        packed, (xn, bounds) = parts.probes([c, axes, semi, u_rows, directions, b, jac, f0,
                                             slope, q, lam, sampled, higher, pre],
                                            (bias_set.center,))
        check_finite_batch(packed, "predicted set")
    return _from_rows(mdl, b, xn, cn, a_mat, b_d, b_w, resid, bounds)


def _predict_symbolic(kernel: PackedKernel, c: np.ndarray, x_shape: np.ndarray,
                      cov: np.ndarray, u: np.ndarray, mdl: Model, c_w: np.ndarray,
                      bias_set: Ellipsoid) -> BatchPrediction:
    """:func:`predict_trusted` through the CasADi function of ``setnmpc._symbolic_prediction``."""
    bsz = c.shape[0]
    n = mdl.nx
    d_val, d_axes = factor_bias(bias_set)
    axes, semi, semi_d = factor(x_shape, d_val)
    rows = [c, x_shape.reshape(bsz, n * n), cov.reshape(bsz, n * n), axes, semi, semi_d,
            u if u.shape[0] == bsz else np.broadcast_to(u, (bsz, mdl.nu))]
    shared = (bias_set.center, d_axes, bias_set.shape.ravel(), c_w.ravel())
    packed, (b, xn, cn, a_mat, b_d, b_w, resid) = kernel(rows, shared)
    check_finite_batch(packed, "predicted set")
    return _from_rows(mdl, b, xn, cn, a_mat, b_d, b_w, resid, None)


def _from_rows(mdl: Model, b: np.ndarray, xn: np.ndarray, cn: np.ndarray, a_mat: np.ndarray,
               b_d: np.ndarray, b_w: np.ndarray, resid: np.ndarray,
               bounds: np.ndarray | None) -> BatchPrediction:
    """A :class:`BatchPrediction` from the rows of a symbolic path (checked finite).

    ``A X Aᵀ``, ``B C Bᵀ`` (symmetrized) and their positively weighted sums are PSD
    by construction for PSD ``X, C, D, C_w``: only non-finite numbers can go wrong,
    and the callers check those on the packed output.
    The column-major ``vec`` of an ``(r, q)`` matrix, read row-major, is its transpose.
    """
    bsz = b.shape[0]
    n, nd, nw = mdl.nx, mdl.nd, mdl.nw
    return BatchPrediction(b, xn.reshape(bsz, n, n), cn.reshape(bsz, n, n), resid[:, 0],
                           a_mat.reshape(bsz, n, n).transpose(0, 2, 1),
                           b_d.reshape(bsz, nd, n).transpose(0, 2, 1),
                           b_w.reshape(bsz, nw, n).transpose(0, 2, 1), bounds)


def _predict_numpy(c: np.ndarray, x_shape: np.ndarray, cov: np.ndarray, u: np.ndarray,
                   mdl: Model, c_w: np.ndarray, bias_set: Ellipsoid, m: int, weight: float,
                   inflate: bool) -> BatchPrediction:
    """:func:`predict_trusted` in numpy: the oracle of the symbolic paths, and the path
    of models without an SX form."""
    bsz = c.shape[0]
    n, nd, nw = mdl.nx, mdl.nd, mdl.nw
    joint_c = np.concatenate([c, np.broadcast_to(bias_set.center, (bsz, nd))], axis=1)
    joint_x = np.zeros((bsz, n + nd, n + nd))
    joint_x[:, :n, :n] = x_shape
    joint_x[:, n:, n:] = bias_set.shape
    samples = axis_points_batch(joint_c, joint_x, m)
    n_pts = samples.points.shape[1]
    flat = samples.points.reshape(-1, n + nd)
    u_pts = np.repeat(np.broadcast_to(u, (bsz, mdl.nu)), n_pts, axis=0)
    if weight > 0.0:
        values, a_x, a_d, a_w = mdl.evaluate_batch(flat[:, :n], u_pts, None, flat[:, n:])
        jac = np.concatenate([a_x, a_d], axis=2).reshape(bsz, n_pts, n, n + nd)
        b_w = a_w.reshape(bsz, n_pts, n, nw)[:, 0]
    else:
        values = mdl.step_batch(flat[:, :n], u_pts, None, flat[:, n:])
        _, a_x, a_d, b_w = mdl.evaluate_batch(c, u, None, bias_set.center)
        jac = np.concatenate([a_x, a_d], axis=2)[:, None]
    values = values.reshape(bsz, n_pts, n)
    b, fitted, residual = fit_affine(samples, values, jac, weight)
    a_mat, b_d = fitted[:, :, :n], fitted[:, :, n:]

    cov_next = sandwich(a_mat, cov) + sandwich(b_w, c_w)
    shape_next = minkowski_trace_batch(sandwich(a_mat, x_shape), sandwich(b_d, bias_set.shape))
    bounds = None
    if inflate:
        u_probe = np.repeat(np.broadcast_to(u, (bsz, mdl.nu)), 4 * n, axis=0)
        bounds = linearization_bounds(
            samples, values, jac, b, fitted,
            lambda p: mdl.step_batch(p[:, :n], u_probe, None, p[:, n:]))
        shape_next = minkowski_trace_batch(shape_next, box_shape(bounds))
    check_finite_batch(b, "predicted centre")
    return BatchPrediction(b, check_psd_batch(shape_next, "predicted mean-set shape"),
                           check_psd_batch(cov_next, "predicted covariance"), residual,
                           a_mat, b_d, b_w, bounds)


def predict(state_set: GaussianSet, model: Model, u: ArrayLike, noise_cov: object,
            bias_set: Ellipsoid, *, points_per_axis: int = 1, jacobian_weight: float = 1.0,
            inflate: bool = True) -> GaussianSet:
    """Nonlinear prediction of one set of densities through ``x⁺ = a(x, u, w, d)``.

    A thin wrapper around :func:`predict_batch` with ``B = 1``; see there for the
    equations (Hekler, Lyons, Noack and Hanebeck, CCA 2010).

    Parameters
    ----------
    state_set : GaussianSet
        The set of densities ``(E(c, X), C)`` at the current step.
    model : Model
        ``x⁺ = a(x, u, w, d)``.
    u : array_like, shape (nu,)
        The input applied during the step.
    noise_cov : array_like, shape (nw, nw)
        ``C_w`` of the zero-mean Gaussian noise ``w``.
    bias_set : Ellipsoid
        ``E(d̂, D)``, the bound of the systematic error ``d``.
    points_per_axis : int
        ``m``, the points per principal semi-axis of the joint ellipsoid of ``(x, d)``.
    jacobian_weight : float
        ``ω``: weight of the exact Jacobians in the fit (0 = values only).
    inflate : bool
        Add the bounded linearization error to ``X⁺`` so that the predicted set
        encloses the nonlinear prediction (default on, as in the filter).

    Returns
    -------
    GaussianSet
        ``(E(c⁺, X⁺), C⁺)``. The fit's diagnostics (fitted ``A``, ``B_d``, ``B_w``,
        residuals, remainder bounds) are fields of :func:`predict_batch`'s result,
        whose :meth:`BatchPrediction.state_set` gives this set.
    """
    s = _check_set(state_set)
    mdl = check_model(model)
    u_vec = as_vector(u, "u", mdl.nu)
    c_w, m, weight, infl = _check_options(mdl, noise_cov, bias_set, points_per_axis,
                                          jacobian_weight, inflate)
    # a GaussianSet is valid by construction: no re-check of its shape and covariance
    out = predict_trusted(s.center[None], s.mean_set.shape[None], s.cov[None], u_vec[None],
                          mdl, c_w, bias_set, m, weight, infl)
    # predict_trusted checked the results (finite; PSD by construction or checked)
    return GaussianSet._trusted(out.centers[0], out.shapes[0], out.covs[0])
