"""The numpy reference path of the nonlinear prediction: the oracle of the compiled path.

:func:`predict_reference` states the prediction of :func:`setnmpc.predict_batch`
with numpy arrays and the model's mapped functions, one equation per step:
the axis points of the joint ellipsoid (:func:`setnmpc.linearization.axis_points_batch`),
the affine fit (:func:`setnmpc.linearization.fit_affine`), the sandwiches and the
trace-optimal outer sums, and with ``inflate=True`` the componentwise bound of the
linearization error (:func:`setnmpc.remainder.linearization_bounds`). It is the
path of models without an SX form, and the compiled path
(:mod:`setnmpc.prediction.compiled`) is tested against it.
"""

from __future__ import annotations

import numpy as np

from ..ellipsoid import Ellipsoid
from ..linearization import (
    axis_points_batch,
    check_finite_batch,
    check_psd_batch,
    fit_affine,
    minkowski_trace_batch,
    sandwich,
)
from ..model import Model
from ..remainder import box_shape, linearization_bounds
from .result import BatchPrediction


def predict_reference(c: np.ndarray, x_shape: np.ndarray, cov: np.ndarray, u: np.ndarray,
                   mdl: Model, c_w: np.ndarray, bias_set: Ellipsoid, m: int, weight: float,
                   inflate: bool) -> BatchPrediction:
    """The prediction of ``B`` checked sets in numpy: the oracle of the compiled path.

    It runs for models without an SX form and is what
    ``tests/test_symbolic_prediction.py`` compares the compiled path with. The
    arguments are those of :func:`setnmpc.prediction._predict_batch` (checked, not
    re-checked here); the equations those of :func:`setnmpc.predict_batch`.

    Parameters
    ----------
    c, x_shape, cov, u, mdl, c_w, bias_set, m, weight, inflate
        As :func:`setnmpc.prediction._predict_batch`: the sets ``(B, n)``,
        ``(B, n, n)``, ``(B, n, n)``, the inputs ``(1 or B, nu)``, the model, ``C_w``,
        ``E(d̂, D)``, the points per semi-axis, ``ω`` and whether to inflate.

    Returns
    -------
    BatchPrediction

    Raises
    ------
    BatchError
        Naming the batch index of a predicted set that is not finite or not PSD.
    """
    bsz = c.shape[0]
    n, nd, nw = mdl.nx, mdl.nd, mdl.nw
    # the joint ellipsoid E((c, d̂), blkdiag(X, D)) of state and systematic error
    joint_c = np.concatenate([c, np.broadcast_to(bias_set.center, (bsz, nd))], axis=1)
    joint_x = np.zeros((bsz, n + nd, n + nd))
    joint_x[:, :n, :n] = x_shape
    joint_x[:, n:, n:] = bias_set.shape
    # its centre and the 2m points t sᵢ vᵢ on every principal semi-axis (w = 0)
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
    # a ≈ b + A (x − c) + B_d (d − d̂): the value-and-Jacobian least-squares fit
    b, fitted, residual = fit_affine(samples, values, jac, weight)
    a_mat, b_d = fitted[:, :, :n], fitted[:, :, n:]

    # C⁺ = A C Aᵀ + B_w C_w B_wᵀ and X⁺ = outer(A X Aᵀ ⊕ B_d D B_dᵀ), trace-optimal p
    cov_next = sandwich(a_mat, cov) + sandwich(b_w, c_w)
    shape_next = minkowski_trace_batch(sandwich(a_mat, x_shape), sandwich(b_d, bias_set.shape))
    bounds = None
    if inflate:
        # |ε_k| ≤ r_k over the joint set (setnmpc.remainder), added as the box
        # E(0, diag(r_k Σ_j r_j)) by one more outer sum
        u_probe = np.repeat(np.broadcast_to(u, (bsz, mdl.nu)), 4 * n, axis=0)
        bounds = linearization_bounds(
            samples, values, jac, b, fitted,
            lambda p: mdl.step_batch(p[:, :n], u_probe, None, p[:, n:]))
        shape_next = minkowski_trace_batch(shape_next, box_shape(bounds))
    check_finite_batch(b, "predicted centre")
    return BatchPrediction(b, check_psd_batch(shape_next, "predicted mean-set shape"),
                           check_psd_batch(cov_next, "predicted covariance"), residual,
                           a_mat, b_d, b_w, bounds)
