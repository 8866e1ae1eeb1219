r"""The compiled CasADi path of :func:`setnmpc.predict_batch` (the default for SX models).

``inflate=False`` runs one CasADi function per set, :func:`~setnmpc.prediction.
symbolic.prediction_node`, mapped over the batch (:func:`predict_compiled`).

``inflate=True`` (the enclosing prediction) needs the eigenvectors of each
component's curvature ``Q_k = Lᵀ ∇²f_k L`` to place the probes of
:func:`setnmpc.remainder.linearization_bounds`, and CasADi has no symbolic
eigendecomposition. So the prediction of one set runs in three parts, each a
re-statement of the numpy oracle (:func:`setnmpc.prediction.reference.predict_reference`):

A. (CasADi) the axis points of the joint ellipsoid in the oracle's own basis
   (the ``eigh`` of ``blkdiag(X, D)``, so the curvatures, their eigenvectors and the
   probes are the oracle's), the fit, ``C⁺``, ``A X Aᵀ ⊕ B_d D B_dᵀ``, the
   curvatures ``Q_k`` from central differences of the exact Jacobians, the largest
   fit errors and deviations from the quadratic model at the axis points;
B. (numpy) ``eigh`` of every ``Q_k``: the probe directions ``±v_min, ±v_max`` and
   the eigenvalue range (:func:`probe_directions`);
C. (CasADi) the model at the probes, the bounds ``r_k`` (model part, sampled
   errors, terms beyond second order) and ``X⁺ = (A X Aᵀ ⊕ B_d D B_dᵀ) ⊕ E(0, diag(r_k Σ_j r_j))``.

With ``jacobian_weight = 0`` the oracle has no curvature (bounds from the sampled
errors at the axis points only), and part A alone gives ``X⁺``. Every function has
named inputs and outputs; part C's inputs carry the names of the part-A outputs
they receive. ``tests/test_symbolic_prediction.py`` checks all of it against the
oracle.
"""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from ..cache import Cache
from ..ellipsoid import Ellipsoid
from ..linearization import check_finite_batch, eig_batch
from ..model import Model
from .kernel_map import PackedKernel, factor
from .result import BatchPrediction
from .symbolic import (
    SHARED_NAMES,
    AxisEvaluation,
    NotSymbolic,
    axis_evaluations,
    dynamics_sx,
    fit_from_evaluations,
    minkowski_trace,
    prediction_node,
    sandwich,
)

#: How many models' compiled prediction functions are kept per cache.
NODE_CACHE_SIZE = 32

#: Inputs of part A, in order; ``d_hat, D, C_w`` are the same for every set of a batch.
PART_A_INPUTS = ("c", "X", "C", "J_axes", "J_semi", "u", "d_hat", "D", "C_w")
PART_A_SHARED = ("d_hat", "D", "C_w")
#: Outputs of part A for every weight ...
COMMON_OUTPUTS = ("c_next", "C_next", "A", "B_d", "B_w", "residual")
#: ... then, with ``ω = 0``, the final shape and bounds; with ``ω > 0``, what part C needs.
FINAL_OUTPUTS = ("X_next", "bounds")
TO_PROBES = ("X_pre", "Q", "sampled", "higher", "J", "f0", "slope")
#: Inputs of part C: the set, the probe directions and eigenvalue range of part B, and
#: the part-A outputs :data:`TO_PROBES` (with ``c_next``) under their own names.
PART_C_INPUTS = ("c", "J_axes", "J_semi", "u", "probe_v", "lam", "c_next", *TO_PROBES,
                 "d_hat")


class InflatedPrediction(NamedTuple):
    """Parts A and C of the module docstring, mapped over sets (C is ``None`` for ``ω = 0``)."""

    first: PackedKernel
    probes: PackedKernel | None


def cached_for_model(cache: Cache, model: Model, m: int, weight: float,
                     build: object) -> object:
    """``build()`` once per ``(model, m, weight)`` and process; ``None`` if it raises
    :class:`NotSymbolic` (the model has no SX form: the numpy oracle then runs)."""
    def guarded() -> object:
        try:
            return build()  # type: ignore[operator]
        except NotSymbolic:
            return None

    return cache.get_or_build((id(model), int(m), float(weight)), guarded, owner=model)


_NODES: Cache[PackedKernel | None] = Cache("prediction functions", NODE_CACHE_SIZE)
_INFLATED: Cache[InflatedPrediction | None] = Cache("enclosing prediction functions",
                                                    NODE_CACHE_SIZE)


def mapped_prediction(model: Model, m: int, weight: float) -> PackedKernel | None:
    """:func:`~setnmpc.prediction.symbolic.prediction_node` of ``model``, mapped over sets
    and cached per process.

    The input ``u`` is mapped with the sets; ``d_hat, V_D, D, C_w`` are shared.
    ``None`` when the model has no SX form (the numpy oracle then runs).
    """
    def build() -> PackedKernel:
        return PackedKernel(prediction_node(model, m, weight), shared=SHARED_NAMES)

    return cached_for_model(_NODES, model, m, weight, build)  # type: ignore[return-value]


def mapped_inflated(model: Model, m: int, weight: float) -> InflatedPrediction | None:
    """Parts A and C for ``model``, mapped over sets and cached per process.

    ``None`` when the model has no SX form (the numpy oracle then runs).
    """
    def build() -> InflatedPrediction:
        first, probes = _parts(model, m, weight)
        return InflatedPrediction(PackedKernel(first, shared=PART_A_SHARED),
                                  None if probes is None
                                  else PackedKernel(probes, shared=("d_hat",)))

    return cached_for_model(_INFLATED, model, m, weight, build)  # type: ignore[return-value]


def factor_bias(bias_set: Ellipsoid) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (rank-cut as :class:`Ellipsoid`) and unit axes, flattened column by
    column, of the bias shape ``D`` (cached on the ellipsoid)."""
    if bias_set.dim == 0:
        return np.zeros(0), np.zeros(0)
    val, vec = bias_set._eig
    return val, vec.T.ravel()


def predict_compiled(kernel: PackedKernel, c: np.ndarray, x_shape: np.ndarray,
                     cov: np.ndarray, u: np.ndarray, mdl: Model, c_w: np.ndarray,
                     bias_set: Ellipsoid) -> BatchPrediction:
    """The prediction of ``B`` checked sets with ``inflate=False`` through ``kernel``
    (:func:`mapped_prediction`); arguments as :func:`setnmpc.prediction._predict_batch`."""
    bsz = c.shape[0]
    n = mdl.nx
    # step 1 of prediction_node in numpy: the principal axes of X and D
    d_val, d_axes = factor_bias(bias_set)
    axes, semi, semi_d = factor(x_shape, d_val)
    rows = dict(c=c, X=x_shape.reshape(bsz, n * n), C=cov.reshape(bsz, n * n), V=axes,
                s=semi, s_d=semi_d,
                u=u if u.shape[0] == bsz else np.broadcast_to(u, (bsz, mdl.nu)))
    shared = dict(d_hat=bias_set.center, V_D=d_axes, D=bias_set.shape.ravel(),
                  C_w=c_w.ravel())
    packed, out = kernel(rows, shared)
    check_finite_batch(packed, "predicted set")
    return _from_rows(mdl, out, None)


def predict_inflated(parts: InflatedPrediction, c: np.ndarray, x_shape: np.ndarray,
                     cov: np.ndarray, u: np.ndarray, mdl: Model, c_w: np.ndarray,
                     bias_set: Ellipsoid) -> BatchPrediction:
    """The prediction of ``B`` checked sets with ``inflate=True`` through parts A–C
    (:func:`mapped_inflated`); arguments as :func:`setnmpc.prediction._predict_batch`."""
    bsz = c.shape[0]
    n, nd = mdl.nx, mdl.nd
    nz = n + nd
    joint = np.zeros((bsz, nz, nz))
    joint[:, :n, :n] = x_shape
    joint[:, n:, n:] = bias_set.shape
    val, vec = eig_batch(joint)                 # the oracle's basis (axis_points_batch)
    axes = np.swapaxes(vec, 1, 2).reshape(bsz, nz * nz)
    semi = np.sqrt(val)
    u_rows = np.broadcast_to(u, (bsz, mdl.nu))
    set_rows = dict(c=c, J_axes=axes, J_semi=semi, u=u_rows)
    # part A: fit, C⁺, the sum without the remainder, and the curvatures
    packed, out = parts.first({**set_rows, "X": x_shape.reshape(bsz, n * n),
                               "C": cov.reshape(bsz, n * n)},
                              dict(d_hat=bias_set.center, D=bias_set.shape.ravel(),
                                   C_w=c_w.ravel()))
    check_finite_batch(packed, "predicted set")
    if parts.probes is not None:
        # part B: the probe directions from the eigenvectors of every Q_k
        directions, lam = probe_directions(out["Q"].reshape(bsz, n, nz, nz))
        passed = {name: out[name] for name in ("c_next", *TO_PROBES)}
        packed, final = parts.probes({**set_rows, "probe_v": directions, "lam": lam, **passed},
                                     dict(d_hat=bias_set.center))
        check_finite_batch(packed, "predicted set")
        # part C: the remainder bounds and X⁺ with their box
        out = {**out, **final}
    return _from_rows(mdl, out, out["bounds"])


def _from_rows(mdl: Model, out: dict[str, np.ndarray], bounds: np.ndarray | None
               ) -> BatchPrediction:
    """A :class:`BatchPrediction` from the named output rows of a compiled path.

    ``A X Aᵀ``, ``B C Bᵀ`` (symmetrized) and their positively weighted sums are PSD
    by construction for PSD ``X, C, D, C_w``: only non-finite numbers can go wrong,
    and the callers check those on the packed output.
    The column-major ``vec`` of an ``(r, q)`` matrix, read row-major, is its transpose.
    """
    b = out["c_next"]
    bsz = b.shape[0]
    n, nd, nw = mdl.nx, mdl.nd, mdl.nw
    return BatchPrediction(b, out["X_next"].reshape(bsz, n, n),
                           out["C_next"].reshape(bsz, n, n), out["residual"][:, 0],
                           out["A"].reshape(bsz, n, n).transpose(0, 2, 1),
                           out["B_d"].reshape(bsz, nd, n).transpose(0, 2, 1),
                           out["B_w"].reshape(bsz, nw, n).transpose(0, 2, 1), bounds)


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
    """Parts A and C of the module docstring as CasADi functions (C is ``None`` for ``ω = 0``).

    Part A has inputs :data:`PART_A_INPUTS` and outputs :data:`COMMON_OUTPUTS`, then
    :data:`FINAL_OUTPUTS` (``ω = 0``) or :data:`TO_PROBES`; part C has inputs
    :data:`PART_C_INPUTS` and outputs :data:`FINAL_OUTPUTS`. ``J_axes``, ``J_semi``
    are the unit axes (column by column) and semi-axes of the joint ellipsoid.
    """
    n, nd, nw = model.nx, model.nd, model.nw
    nz, k = n + nd, n
    dyn = dynamics_sx(model)
    sizes = dict(c=n, X=n * n, C=n * n, J_axes=nz * nz, J_semi=nz, u=model.nu, d_hat=nd,
                 D=nd * nd, C_w=nw * nw)
    sym = {name: ca.SX.sym(name, sizes[name]) for name in PART_A_INPUTS}
    c, js, u, d_hat = sym["c"], sym["J_semi"], sym["u"], sym["d_hat"]
    jv = ca.reshape(sym["J_axes"], nz, nz)
    axes = [jv[:, i] for i in range(nz)]
    root = ca.horzcat(*(js[i] * axes[i] for i in range(nz)))            # L = V diag(s)
    center = ca.vertcat(c, d_hat)
    w0 = ca.DM.zeros(nw)

    def evaluate(z: ca.SX) -> tuple[ca.SX, ca.SX]:
        out = dyn(x=z[:n], u=u, w=w0, d=z[n:])
        return out["a"], ca.horzcat(out["a_x"], out["a_d"])

    # Part A. The fit a ≈ b + J (z − ẑ) at the axis points (as prediction_node, steps 1-3)
    evals = axis_evaluations(evaluate, center, axes, js, m)
    b, jac, resid = fit_from_evaluations(evals, center, axes, js, m, float(weight), k)
    a_mat, b_d = jac[:, :n], jac[:, n:]
    b_w = dyn(x=c, u=u, w=w0, d=d_hat)["a_w"]
    # C⁺ = A C Aᵀ + B_w C_w B_wᵀ and the outer sum A X Aᵀ ⊕ B_d D B_dᵀ (step 4)
    cov_next = sandwich(a_mat, ca.reshape(sym["C"], n, n)) + \
        sandwich(b_w, ca.reshape(sym["C_w"], nw, nw))
    shape_pre = minkowski_trace(sandwich(a_mat, ca.reshape(sym["X"], n, n)),
                                sandwich(b_d, ca.reshape(sym["D"], nd, nd)))
    # the largest fit error |a(z_j) − b − J (z_j − ẑ)| over the kept axis points
    sampled = _vmax([e.kept * _abs_error(b, jac, center, e.point, e.value) for e in evals])
    out_a = dict(c_next=b, C_next=ca.vec(cov_next), A=ca.vec(a_mat), B_d=ca.vec(b_d),
                 B_w=ca.vec(b_w), residual=resid)
    ins_a = [sym[name] for name in PART_A_INPUTS]
    if weight <= 0.0:   # no curvature: the sampled errors at the axis points bound it
        out_a.update(X_next=ca.vec(_box_sum(shape_pre, sampled)), bounds=sampled)
        final = (*COMMON_OUTPUTS, *FINAL_OUTPUTS)
        first = ca.Function("setnmpc_predict_inflated", ins_a,
                            [ca.densify(out_a[o]) for o in final], list(PART_A_INPUTS),
                            list(final))
        return first, None
    # the curvatures Q_k and the quadratic model f(ẑ) + (∇f L) v + ½ vᵀ Q_k v;
    # "higher": its largest deviation from f at the axis points (terms beyond second order)
    q = _curvatures(evals, root, nz, k)
    f0, slope = evals[0].value, ca.mtimes(evals[0].jacobian, root)
    unit = [ca.DM.zeros(nz) if e.axis < 0 else e.step * ca.DM.eye(nz)[:, e.axis] for e in evals]
    higher = _vmax([e.kept * ca.fabs(e.value - _quadratic(f0, slope, q, v))
                    for e, v in zip(evals, unit, strict=True)])
    out_a.update(X_pre=ca.vec(shape_pre), Q=ca.vertcat(*(ca.vec(qk) for qk in q)),
                 sampled=sampled, higher=higher, J=ca.vec(jac), f0=f0, slope=ca.vec(slope))
    names = (*COMMON_OUTPUTS, *TO_PROBES)
    first = ca.Function("setnmpc_predict_inflated", ins_a, [ca.densify(out_a[o]) for o in names],
                        list(PART_A_INPUTS), list(names))
    # Part C: the probes ẑ ± L v and the bounds.
    n_probe = 4 * k
    sizes_c = dict(c=n, J_axes=nz * nz, J_semi=nz, u=model.nu, probe_v=nz * n_probe,
                   lam=2 * k, c_next=k, X_pre=n * n, Q=k * nz * nz, sampled=k, higher=k,
                   J=k * nz, f0=k, slope=k * nz, d_hat=nd)
    sym_c = {name: sym[name] if name in sym else ca.SX.sym(name, sizes_c[name])
             for name in PART_C_INPUTS}
    bf, f0f, lam = sym_c["c_next"], sym_c["f0"], sym_c["lam"]       # lam: λ_min then λ_max
    jac_m, slope_m = ca.reshape(sym_c["J"], k, nz), ca.reshape(sym_c["slope"], k, nz)
    qf = sym_c["Q"]
    qs = [ca.reshape(qf[r * nz * nz:(r + 1) * nz * nz], nz, nz) for r in range(k)]
    probe_err, probe_dev = sym_c["sampled"], sym_c["higher"]
    for p in range(n_probe):
        v = sym_c["probe_v"][p * nz:(p + 1) * nz]
        z = center + ca.mtimes(root, v)
        val = dyn(x=z[:n], u=u, w=w0, d=z[n:])["a"]
        # the fit error and the deviation from the quadratic model at the probe
        probe_err = ca.fmax(probe_err, _abs_error(bf, jac_m, center, z, val))
        probe_dev = ca.fmax(probe_dev, ca.fabs(val - _quadratic(f0f, slope_m, qs, v)))
    # r_k: the quadratic model's error range over the ellipsoid (½ λ of Q_k against the
    # offset β = b − f(ẑ)), at least the sampled errors, plus the higher-order terms
    beta = bf - f0f
    top = 0.5 * ca.fmax(lam[k:], 0.0)
    low = 0.5 * ca.fmin(lam[:k], 0.0)
    bounds = ca.fmax(ca.fmax(ca.fabs(top - beta), ca.fabs(beta - low)), probe_err) + probe_dev
    # X⁺ = (A X Aᵀ ⊕ B_d D B_dᵀ) ⊕ E(0, diag(r_k Σ_j r_j))
    shape_next = _box_sum(ca.reshape(sym_c["X_pre"], n, n), bounds)
    probes = ca.Function("setnmpc_predict_probes", [sym_c[name] for name in PART_C_INPUTS],
                         [ca.densify(ca.vec(shape_next)), ca.densify(bounds)],
                         list(PART_C_INPUTS), list(FINAL_OUTPUTS))
    return first, probes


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
