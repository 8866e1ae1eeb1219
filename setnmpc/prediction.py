"""Prediction of sets of densities through linear dynamics.

For ``x⁺ = A x + B_u u + B_w w + B_d d`` with ``w ~ N(0, C_w)`` and
``d ∈ E(d̂, D)`` every member ``N(m, C)`` maps to ``N(A m + B_u u + B_d d, C⁺)``,
so the predicted set is again a set of Gaussians with a common covariance.
"""

from __future__ import annotations

from ._validation import as_matrix, as_psd, as_vector
from .densities import GaussianSet
from .ellipsoid import Ellipsoid
from .minkowski import Method, minkowski_sum


def _check_set(state_set: object) -> GaussianSet:
    if not isinstance(state_set, GaussianSet):
        raise TypeError(f"state_set must be a GaussianSet, got {type(state_set).__name__}")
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
    """
    s = _check_set(state_set)
    n = s.dim
    a = as_matrix(A, "A", n, n)
    u_vec = as_vector(u, "u")
    b_u = as_matrix(B_u, "B_u", n, u_vec.size)
    c_w = as_psd(noise_cov, "noise_cov")
    b_w = as_matrix(B_w, "B_w", n, c_w.shape[0])
    if not isinstance(bias_set, Ellipsoid):
        raise TypeError(f"bias_set must be an Ellipsoid, got {type(bias_set).__name__}")
    b_d = as_matrix(B_d, "B_d", n, bias_set.dim)
    if method not in ("trace", "volume"):
        raise ValueError(f"method must be 'trace' or 'volume', got {method!r}")
    cov = a @ s.cov @ a.T + b_w @ c_w @ b_w.T
    mapped = s.mean_set.affine(a, b_u @ u_vec)
    bias = bias_set.affine(b_d)
    return GaussianSet(minkowski_sum(mapped, bias, method=method), 0.5 * (cov + cov.T))


