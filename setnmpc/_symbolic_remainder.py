r"""The enclosing prediction (``inflate=True``) as two CasADi functions and one ``eigh``.

:func:`setnmpc.remainder.linearization_bounds` needs the eigenvectors of each
component's curvature ``Q_k = Lᵀ ∇²f_k L`` to place its probes, and CasADi has no
symbolic eigendecomposition. So the prediction of one set runs in three parts,
each a re-statement of the numpy path (``setnmpc.prediction._predict_numpy``):

A. (CasADi) the axis points of the joint ellipsoid in the numpy path's own basis
   (the ``eigh`` of ``blkdiag(X, D)``, so the curvatures, their eigenvectors and the
   probes are the numpy path's), the fit, ``C⁺``, ``A X Aᵀ ⊕ B_d D B_dᵀ``, the
   curvatures ``Q_k`` from central differences of the exact Jacobians, the largest
   fit errors and deviations from the quadratic model at the axis points;
B. (numpy) ``eigh`` of every ``Q_k``: the probe directions ``±v_min, ±v_max`` and
   the eigenvalue range;
C. (CasADi) the model at the probes, the bounds ``r_k`` (model part, sampled
   errors, terms beyond second order) and ``X⁺ = (A X Aᵀ ⊕ B_d D B_dᵀ) ⊕ E(0, diag(r_k Σ_j r_j))``.

With ``jacobian_weight = 0`` the numpy path has no curvature (bounds from the
sampled errors at the axis points only), and part A alone gives ``X⁺``.
``tests/test_symbolic_prediction.py`` checks all of it against the numpy path.
"""

from __future__ import annotations

import threading
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from ._kernel_map import MappedKernel
from ._symbolic_prediction import (
    AxisEvaluation,
    axis_evaluations,
    cached_for_model,
    dynamics_sx,
    fit_from_evaluations,
    minkowski_trace,
    sandwich,
)
from .model import Model

#: Trailing inputs of part A that are the same for every set of a batch: ``d̂, D, C_w``.
SHARED_A = 3


class InflatedPrediction(NamedTuple):
    """Parts A and C of the module docstring, mapped over sets (C is ``None`` for ``ω = 0``)."""

    first: MappedKernel
    probes: MappedKernel | None


def _box_sum(shape: ca.SX, bounds: ca.SX) -> ca.SX:
    """``X ⊕ E(0, diag(r_k Σ_j r_j))``, as ``setnmpc.remainder.box_shape`` and the outer sum."""
    return minkowski_trace(shape, ca.diag(bounds * ca.sum1(bounds)))


def _quadratic(f0: ca.SX, slope: ca.SX, q: list[ca.SX], v: ca.SX | ca.DM) -> ca.SX:
    """``f(ẑ) + (∇f(ẑ) L) v + ½ vᵀ Q_k v`` for every component ``k``."""
    return f0 + ca.mtimes(slope, v) + 0.5 * ca.vertcat(*(ca.bilin(qk, v, v) for qk in q))


def _abs_error(b: ca.SX, jac: ca.SX, center: ca.SX, point: ca.SX, value: ca.SX) -> ca.SX:
    return ca.fabs(value - b - ca.mtimes(jac, point - center))


def _vmax(terms: list[ca.SX]) -> ca.SX:
    out = terms[0]
    for t in terms[1:]:
        out = ca.fmax(out, t)
    return out


def _curvatures(evals: list[AxisEvaluation], root: ca.SX, nz: int, k: int) -> list[ca.SX]:
    """``Q_k``, column ``i`` ``= ½ Lᵀ (∂f_k/∂z(ẑ + sᵢvᵢ) − ∂f_k/∂z(ẑ − sᵢvᵢ))ᵀ``, symmetrized."""
    diffs = []
    for i in range(nz):
        plus = next(e for e in evals if e.axis == i and e.step == 1.0)
        minus = next(e for e in evals if e.axis == i and e.step == -1.0)
        diffs.append(0.5 * (plus.jacobian - minus.jacobian))            # (k, nz)
    out = []
    for row in range(k):
        q = ca.horzcat(*(ca.mtimes(root.T, diffs[i][row, :].T) for i in range(nz)))
        out.append(0.5 * (q + q.T))
    return out


def _parts(model: Model, m: int, weight: float) -> tuple[ca.Function, ca.Function | None]:
    n, nd, nw = model.nx, model.nd, model.nw
    nz, k = n + nd, n
    dyn = dynamics_sx(model)
    c, xf, cf = ca.SX.sym("c", n), ca.SX.sym("X", n * n), ca.SX.sym("C", n * n)
    jvf, js, u = ca.SX.sym("J_axes", nz * nz), ca.SX.sym("J_semi", nz), ca.SX.sym("u", model.nu)
    d_hat, dsf, cwf = ca.SX.sym("d_hat", nd), ca.SX.sym("D", nd * nd), ca.SX.sym("C_w", nw * nw)
    jv = ca.reshape(jvf, nz, nz)
    axes = [jv[:, i] for i in range(nz)]
    root = ca.horzcat(*(js[i] * axes[i] for i in range(nz)))            # L = V diag(s)
    center = ca.vertcat(c, d_hat)
    w0 = ca.DM.zeros(nw)

    def evaluate(z: ca.SX) -> tuple[ca.SX, ca.SX]:
        val, a_x, a_d, _ = dyn(z[:n], u, w0, z[n:])
        return val, ca.horzcat(a_x, a_d)

    evals = axis_evaluations(evaluate, center, axes, js, m)
    b, jac, resid = fit_from_evaluations(evals, center, axes, js, m, float(weight), k)
    a_mat, b_d = jac[:, :n], jac[:, n:]
    b_w = dyn(c, u, w0, d_hat)[3]
    cov_next = sandwich(a_mat, ca.reshape(cf, n, n)) + sandwich(b_w, ca.reshape(cwf, nw, nw))
    shape_pre = minkowski_trace(sandwich(a_mat, ca.reshape(xf, n, n)),
                                sandwich(b_d, ca.reshape(dsf, nd, nd)))
    sampled = _vmax([e.kept * _abs_error(b, jac, center, e.point, e.value) for e in evals])
    common = [b, ca.vec(cov_next), ca.vec(a_mat), ca.vec(b_d), ca.vec(b_w), resid]
    args_a = [c, xf, cf, jvf, js, u, d_hat, dsf, cwf]
    if weight <= 0.0:   # no curvature: the sampled errors at the axis points bound it
        first = ca.Function("setnmpc_predict_inflated", args_a,
                            [ca.densify(o) for o in
                             [*common, ca.vec(_box_sum(shape_pre, sampled)), sampled]])
        return first, None
    q = _curvatures(evals, root, nz, k)
    f0, slope = evals[0].value, ca.mtimes(evals[0].jacobian, root)
    unit = [ca.DM.zeros(nz) if e.axis < 0 else e.step * ca.DM.eye(nz)[:, e.axis] for e in evals]
    higher = _vmax([e.kept * ca.fabs(e.value - _quadratic(f0, slope, q, v))
                    for e, v in zip(evals, unit, strict=True)])
    q_out = ca.vertcat(*(ca.vec(qk) for qk in q))
    first = ca.Function("setnmpc_predict_inflated", args_a,
                        [ca.densify(o) for o in [*common, ca.vec(shape_pre), q_out, sampled,
                                                 higher, ca.vec(jac), f0, ca.vec(slope)]])
    # Part C: the probes ẑ ± L v and the bounds.
    n_probe = 4 * k
    pvf = ca.SX.sym("probe_v", nz * n_probe)
    bf, jacf = ca.SX.sym("b", k), ca.SX.sym("jac", k * nz)
    f0f, slopef = ca.SX.sym("f0", k), ca.SX.sym("slope", k * nz)
    qf, lam = ca.SX.sym("Q", k * nz * nz), ca.SX.sym("lam", 2 * k)   # λ_min then λ_max
    sampled_in, higher_in, pre = ca.SX.sym("sampled", k), ca.SX.sym("higher", k), \
        ca.SX.sym("X_pre", n * n)
    jac_m, slope_m = ca.reshape(jacf, k, nz), ca.reshape(slopef, k, nz)
    qs = [ca.reshape(qf[r * nz * nz:(r + 1) * nz * nz], nz, nz) for r in range(k)]
    probe_err, probe_dev = sampled_in, higher_in
    for p in range(n_probe):
        v = pvf[p * nz:(p + 1) * nz]
        z = center + ca.mtimes(root, v)
        val = dyn(z[:n], u, w0, z[n:])[0]
        probe_err = ca.fmax(probe_err, _abs_error(bf, jac_m, center, z, val))
        probe_dev = ca.fmax(probe_dev, ca.fabs(val - _quadratic(f0f, slope_m, qs, v)))
    beta = bf - f0f
    top = 0.5 * ca.fmax(lam[k:], 0.0)
    low = 0.5 * ca.fmin(lam[:k], 0.0)
    bounds = ca.fmax(ca.fmax(ca.fabs(top - beta), ca.fabs(beta - low)), probe_err) + probe_dev
    shape_next = _box_sum(ca.reshape(pre, n, n), bounds)
    probes = ca.Function("setnmpc_predict_probes",
                         [c, jvf, js, u, pvf, bf, jacf, f0f, slopef, qf, lam, sampled_in,
                          higher_in, pre, d_hat],
                         [ca.densify(ca.vec(shape_next)), ca.densify(bounds)])
    return first, probes


_CACHE: dict[tuple[int, int, float], tuple[Model, Any]] = {}
_LOCK = threading.Lock()


def mapped_inflated(model: Model, m: int, weight: float) -> InflatedPrediction | None:
    """Parts A and C for ``model``, mapped over sets and cached per process.

    ``None`` when the model has no SX form (the numpy path then runs).
    """
    def build() -> InflatedPrediction:
        first, probes = _parts(model, m, weight)
        return InflatedPrediction(MappedKernel(first, shared=SHARED_A),
                                  None if probes is None else MappedKernel(probes, shared=1))

    return cached_for_model(_CACHE, _LOCK, model, m, weight, build)


def probe_directions(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``±v_min, ±v_max`` of every ``Q_k`` and the eigenvalue range, for part C.

    Parameters
    ----------
    q : numpy.ndarray, shape (B, k, nz, nz)

    Returns
    -------
    directions : numpy.ndarray, shape (B, 4 k nz)
        As ``setnmpc.remainder.probe_points`` orders them.
    lam : numpy.ndarray, shape (B, 2 k)
        ``λ_min(Q_k)`` for every ``k``, then ``λ_max(Q_k)``.
    """
    val, vec = np.linalg.eigh(q)
    extreme = np.stack([vec[..., 0], vec[..., -1]], axis=2)             # (B, k, 2, nz)
    extreme = np.concatenate([extreme, -extreme], axis=2)
    bsz = q.shape[0]
    return extreme.reshape(bsz, -1), np.concatenate([val[..., 0], val[..., -1]], axis=1)
