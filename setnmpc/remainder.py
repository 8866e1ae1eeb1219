"""Per-component bounds of the linearization error of an affine fit over an ellipsoid.

An affine model ``f(z) ≈ b + J (z − ẑ)`` fitted over ``E(ẑ, Z)`` leaves the error
``ε(z) = f(z) − b − J (z − ẑ)``. The set filter must add a set that holds every
``ε(z)`` to stay an enclosure. A ball of radius ``max_j ‖ε(z_j)‖`` over the axis
points (the first version of this toolkit) has two faults that made long runs
diverge (``docs/filter_stability.md``):

* it puts the error of one component on *every* component — on the walking
  robot the along-track error ``T (1 − cos δφ)`` landed on the cross-track and
  heading components, which are (nearly) linear;
* it only samples the principal semi-axes, so it misses the largest error when
  the curvature of ``f`` is not aligned with them.

Here each component ``f_k`` gets its own bound from a second-order model in the
ellipsoid's unit-ball coordinates ``z = ẑ + L v``, ``‖v‖ ≤ 1``:

    f_k(ẑ + L v) ≈ f_k(ẑ) + g_kᵀ v + ½ vᵀ Q_k v,

where ``Q_k = Lᵀ ∇²f_k L`` comes from central differences of the *exact* CasADi
Jacobians at the axis points (exact when ``f_k`` is quadratic). The fit's linear
part matches ``g_k`` by symmetry, so ``ε_k(v) ≈ ½ vᵀ Q_k v − β_k`` with
``β_k = b_k − f_k(ẑ)``; over the unit ball ``½ vᵀ Q_k v`` ranges over
``[½ min(λ_min, 0), ½ max(λ_max, 0)]``. The bound is the largest of that range's
distance to ``β_k`` and the errors actually evaluated at the axis points and at
the extreme directions ``±v`` of each ``Q_k`` (the probes), which also catches
higher-order terms there.

The componentwise bounds ``|ε_k| ≤ r_k`` describe a box; the ellipsoid
``E(0, diag(r_k Σ_j r_j))`` is the trace-minimal one holding it (for the box
corners, ``Σ_k r_k² / (r_k Σ_j r_j) = 1``) and is exactly zero on components that
are linear.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .linearization import AxisPoints, affine_errors


def linearization_bounds(samples: AxisPoints, values: np.ndarray, jacobians: np.ndarray,
                         b: np.ndarray, jac: np.ndarray,
                         evaluate: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Componentwise bounds ``r_k`` of the error of the fit ``f ≈ b + J (z − ẑ)``.

    Parameters
    ----------
    samples : AxisPoints
        The ``N`` axis points of each of ``B`` ellipsoids.
    values : ndarray, shape (B, N, k)
        ``f`` at the axis points.
    jacobians : ndarray, shape (B, N, k, nz) or (B, 1, k, nz)
        Exact ``∂f/∂z`` at the axis points (or at the centre only: then the bound is
        the largest error at the axis points, without curvature or probes).
    b, jac : ndarray, shapes (B, k), (B, k, nz)
        The fit.
    evaluate : callable
        ``evaluate(points)`` with ``points`` of shape ``(M, nz)`` returns ``f`` at
        them, shape ``(M, k)`` (used for the probes).

    Returns
    -------
    ndarray, shape (B, k)
        ``r_k ≥ max_{z ∈ E} |ε_k(z)|`` up to third-order terms (module docstring).
    """
    pts = samples.points
    kept = np.concatenate([np.ones((pts.shape[0], 1), dtype=bool),
                           np.repeat(samples.semi_axes > 0.0, samples.steps.size, axis=1)],
                          axis=1)
    errors = np.abs(affine_errors(b, jac, pts, values)) * kept[:, :, None]
    sampled = errors.max(axis=1)
    q = curvature(samples, jacobians)
    if q is None:
        return sampled
    probes = probe_points(samples, q)
    bsz, n_probe, nz = probes.shape
    probe_values = evaluate(probes.reshape(-1, nz)).reshape(bsz, n_probe, -1)
    with_centre = np.concatenate([pts[:, :1], probes], axis=1)
    probe_vals = np.concatenate([values[:, :1], probe_values], axis=1)
    sampled = np.maximum(sampled, np.abs(affine_errors(b, jac, with_centre, probe_vals)).max(1))
    return remainder_bounds(q, b - values[:, 0], sampled)


def curvature(samples: AxisPoints, jacobians: np.ndarray) -> np.ndarray | None:
    """``Q_k = Lᵀ ∇²f_k L`` in unit-ball coordinates, from the exact Jacobians.

    Parameters
    ----------
    samples : AxisPoints
        The axis points (``m`` per half-axis; the outermost, ``t = ±1``, are used).
    jacobians : ndarray, shape (B, N, k, nz)
        Exact ``∂f/∂z`` at every sample point.

    Returns
    -------
    ndarray, shape (B, k, nz, nz), or None
        ``None`` when only the centre's Jacobian is available.

    Notes
    -----
    ``∂f/∂z(ẑ + sᵢvᵢ) − ∂f/∂z(ẑ − sᵢvᵢ) = 2 sᵢ ∇²f vᵢ`` up to third order, so column
    ``i`` of ``Q_k`` is ``½ Lᵀ (∂f_k/∂z(ẑ + sᵢvᵢ) − ∂f_k/∂z(ẑ − sᵢvᵢ))ᵀ`` (and zero
    on a zero-length axis); the result is symmetrized.
    """
    pts, vec, semi, steps = samples
    bsz, n_pts = pts.shape[:2]
    if jacobians.shape[1] != n_pts:
        return None
    nz = semi.shape[1]
    two_m = steps.size
    m = two_m // 2
    axis_jac = jacobians[:, 1:].reshape(bsz, nz, two_m, *jacobians.shape[2:])
    diff = 0.5 * (axis_jac[:, :, m - 1] - axis_jac[:, :, two_m - 1])   # (B, nz_i, k, nz)
    root = vec * semi[:, None, :]                                      # L = V diag(s)
    # Q[b, k, j, i] = Σ_z L[z, j] diff[b, i, k, z]
    q = np.einsum("bzj,bikz->bkji", root, diff)
    return 0.5 * (q + np.swapaxes(q, -1, -2))


def probe_points(samples: AxisPoints, q: np.ndarray) -> np.ndarray:
    """``ẑ ± L v`` for the top and bottom eigenvectors ``v`` of every ``Q_k``.

    Returns
    -------
    ndarray, shape (B, 4 k, nz)
    """
    pts, vec, semi, _ = samples
    _, eigvec = np.linalg.eigh(q)                                      # (B, k, nz, nz)
    extreme = np.stack([eigvec[..., 0], eigvec[..., -1]], axis=2)      # (B, k, 2, nz)
    root = vec * semi[:, None, :]
    offsets = np.einsum("bzj,bkej->bkez", root, extreme)
    offsets = np.concatenate([offsets, -offsets], axis=2)
    bsz, nz = pts.shape[0], pts.shape[2]
    return pts[:, :1, :] + offsets.reshape(bsz, -1, nz)


def remainder_bounds(q: np.ndarray | None, beta: np.ndarray,
                     sampled: np.ndarray) -> np.ndarray:
    """Componentwise bound ``r_k ≥ max_{z ∈ E} |ε_k(z)|`` (see the module docstring).

    Parameters
    ----------
    q : ndarray, shape (B, k, nz, nz), or None
        The curvatures from :func:`curvature` (``None``: sampled errors only).
    beta : ndarray, shape (B, k)
        ``b_k − f_k(ẑ)``: the fitted offset minus the value at the centre.
    sampled : ndarray, shape (B, k)
        ``max |ε_k|`` over the evaluated points (axis points and probes).

    Returns
    -------
    ndarray, shape (B, k)
    """
    if q is None:
        return sampled
    lam = np.linalg.eigvalsh(q)
    top = 0.5 * np.maximum(lam[..., -1], 0.0)
    low = 0.5 * np.minimum(lam[..., 0], 0.0)
    model = np.maximum(np.abs(top - beta), np.abs(beta - low))
    return np.maximum(model, sampled)


def box_shape(bounds: np.ndarray) -> np.ndarray:
    """Trace-minimal ellipsoid shapes ``diag(r_k Σ_j r_j)`` holding the boxes ``|ε_k| ≤ r_k``.

    Parameters
    ----------
    bounds : ndarray, shape (B, k)

    Returns
    -------
    ndarray, shape (B, k, k)
    """
    total = bounds.sum(axis=1, keepdims=True)
    diag = bounds * total
    out = np.zeros((*bounds.shape, bounds.shape[1]))
    idx = np.arange(bounds.shape[1])
    out[:, idx, idx] = diag
    return out
