"""The public prediction functions: they check their arguments once and call the kernels.

:func:`predict_linear` is the closed form for linear systems; :func:`predict` and
:func:`predict_batch` check their arguments and hand them to :func:`_predict_batch`,
the kernel that trusts them and picks the compiled path or the numpy oracle.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..densities import GaussianSet
from ..ellipsoid import Ellipsoid
from ..errors import DimensionError, InvalidInputError, InvalidTypeError
from ..linearization import check_batch_sets, check_fit_options, check_model
from ..minkowski import Method, minkowski_sum
from ..model import Model
from ..validation import as_bool, as_float_array, as_matrix, as_psd, as_vector, check_finite
from .compiled import mapped_inflated, mapped_prediction, predict_compiled, predict_inflated
from .reference import predict_reference
from .result import BatchPrediction


def _check_set(state_set: object, dim: int | None = None, what: str = "model.nx") -> GaussianSet:
    """``state_set`` if it is a :class:`GaussianSet` (of dimension ``dim``, if given)."""
    if not isinstance(state_set, GaussianSet):
        raise InvalidTypeError(f"state_set must be a GaussianSet, got {type(state_set).__name__}",
                               argument='state_set')
    if dim is not None and state_set.dim != dim:
        raise DimensionError(f"state_set must have dimension {dim} ({what}), got {state_set.dim}",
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
        ``E(d̂, D)``, the bound of the systematic error ``d``
        (:meth:`Ellipsoid.zero_dimensional` for a model without one, ``nd = 0``).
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
        For ``B = 0`` (no set) every field has a batch size of 0.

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
    if bsz == 0:  # an empty batch has an empty prediction (as the distances' batches)
        return _empty_prediction(mdl, infl)
    return _predict_batch(c, x_shape, cov, u, mdl, c_w, bias_set, m, weight, infl)


def _empty_prediction(mdl: Model, inflate: bool) -> BatchPrediction:
    """The prediction of no set: every field with a batch size of 0."""
    n = mdl.nx
    return BatchPrediction(np.zeros((0, n)), np.zeros((0, n, n)), np.zeros((0, n, n)),
                           np.zeros(0), np.zeros((0, n, n)), np.zeros((0, n, mdl.nd)),
                           np.zeros((0, n, mdl.nw)), np.zeros((0, n)) if inflate else None)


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


def _predict_batch(c: np.ndarray, x_shape: np.ndarray, cov: np.ndarray, u: np.ndarray,
                    mdl: Model, c_w: np.ndarray, bias_set: Ellipsoid, m: int, weight: float,
                    inflate: bool) -> BatchPrediction:
    """The kernel of :func:`predict_batch`: it trusts its arguments (no input validation).

    For callers whose data the library validated once where it entered (the
    planner's batched path, the filter): ``c (B, n)``; ``x_shape``, ``cov``
    ``(B, n, n)`` symmetric PSD; ``u (1 or B, nu)`` finite; ``c_w`` the checked noise
    covariance; ``m ≥ 1``, ``weight ≥ 0``.

    Models with an SX form run the compiled CasADi path
    (:mod:`setnmpc.prediction.compiled`), whose results are checked finite (their
    shapes are PSD by construction: sandwiches and positively weighted sums of PSD
    matrices); other models run the numpy oracle
    (:func:`setnmpc.prediction.reference.predict_reference`), which checks finite and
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
            return predict_compiled(kernel, c, x_shape, cov, u, mdl, c_w, bias_set)
    else:
        parts = mapped_inflated(mdl, m, weight)
        if parts is not None:
            return predict_inflated(parts, c, x_shape, cov, u, mdl, c_w, bias_set)
    return predict_reference(c, x_shape, cov, u, mdl, c_w, bias_set, m, weight, inflate)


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

    Raises
    ------
    InvalidTypeError
        If ``state_set`` is not a :class:`GaussianSet`, ``model`` not a
        :class:`Model` or ``bias_set`` not an :class:`Ellipsoid`.
    DimensionError
        If ``state_set`` does not have the model's ``nx`` (``argument="state_set"``),
        ``u`` its ``nu`` or ``bias_set`` its ``nd``.
    InvalidInputError
        For a bad ``noise_cov`` or fit option, as :func:`predict_batch`.
    """
    mdl = check_model(model)
    s = _check_set(state_set, mdl.nx)
    u_vec = as_vector(u, "u", mdl.nu)
    c_w, m, weight, infl = _check_options(mdl, noise_cov, bias_set, points_per_axis,
                                          jacobian_weight, inflate)
    # a GaussianSet is valid by construction: no re-check of its shape and covariance
    out = _predict_batch(s.center[None], s.mean_set.shape[None], s.cov[None], u_vec[None],
                          mdl, c_w, bias_set, m, weight, infl)
    # _predict_batch checked the results (finite; PSD by construction or checked)
    return GaussianSet._new(out.centers[0], out.shapes[0], out.covs[0])
