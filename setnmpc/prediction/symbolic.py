r"""The nonlinear prediction of one set of densities as CasADi SX graphs (building blocks).

:func:`setnmpc.predict_batch` re-stated symbolically, for one set ``(E(c, X), C)``
and input ``u`` (:func:`prediction_node`; the method of Hekler et al. 2010):

1. the axis points ``ẑ + t sᵢ vᵢ`` of the joint ellipsoid ``E((c, d̂), blkdiag(X, D))``
   (``t = ±k/m``); the principal axes ``vᵢ`` and lengths ``sᵢ`` are inputs, computed
   in numpy (:func:`setnmpc.prediction.kernel_map.factor`) — CasADi has no symbolic
   eigendecomposition;
2. the dynamics and their exact Jacobians at every point (``w = 0``);
3. the value-and-Jacobian least-squares fit of
   :func:`setnmpc.linearization.fit_affine` (closed form in the axis coordinates,
   points on zero-length axes masked out);
4. ``C⁺ = A C Aᵀ + B_w C_w B_wᵀ`` and the trace-optimal outer sum
   ``X⁺ = A X Aᵀ ⊕ B_d D B_dᵀ``.

:mod:`setnmpc.prediction.compiled` maps it over sets for
:func:`setnmpc.predict_batch`; the planner's per-level kernel
(``solvers.planning``) inlines it once per input and adds the rewards, and the
symbolic rewards (``formulations.symbolic_rewards``) use :func:`sandwich`,
:func:`minkowski_trace` and :class:`NotSymbolic`. Every function built here has
named inputs and outputs; callers address them by name.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import casadi as ca

from ..model import Model


class NotSymbolic(ValueError):
    """Something has no exact symbolic form (a model, a reward, a wall).

    Attributes
    ----------
    reason : str
        What is missing (planners put it in ``Plan.stats["fallback_reason"]``).
    """

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def symmetric(mat: ca.SX) -> ca.SX:
    """``(M + Mᵀ) / 2``."""
    return 0.5 * (mat + mat.T)


def sandwich(a: ca.SX, x: ca.SX | ca.DM) -> ca.SX:
    """Symmetric ``A X Aᵀ`` (as :func:`setnmpc.linearization.sandwich`)."""
    return symmetric(ca.mtimes([a, x, a.T]))


def minkowski_trace(shape1: ca.SX, shape2: ca.SX) -> ca.SX:
    """Trace-optimal outer Minkowski sum; exact ``X₁ + X₂`` when a summand is zero.

    The same branches as :func:`setnmpc.linearization.minkowski_trace_batch`.
    """
    t1 = ca.sqrt(ca.trace(shape1))
    t2 = ca.sqrt(ca.trace(shape2))
    both = ca.logic_and(t1 > 0, t2 > 0)
    p = t1 / ca.if_else(both, t2, 1.0)
    f1 = ca.if_else(both, 1.0 + 1.0 / ca.if_else(both, p, 1.0), 1.0)
    f2 = ca.if_else(both, 1.0 + p, 1.0)
    return f1 * shape1 + f2 * shape2


def _as_sx(fun: ca.Function, what: str) -> ca.Function:
    if fun.is_a("SXFunction"):
        return fun
    try:
        return fun.expand()
    except RuntimeError as err:
        raise NotSymbolic(f"the MX {what} cannot be expanded to SX: "
                          f"{str(err).splitlines()[0]}") from err


def dynamics_sx(model: Model) -> ca.Function:
    """``(x, u, w, d) ↦ (a, ∂a/∂x, ∂a/∂d, ∂a/∂w)`` as an SX function.

    Returns
    -------
    casadi.Function
        Inputs ``x, u, w, d``; outputs ``a, a_x, a_d, a_w``.

    Raises
    ------
    NotSymbolic
        For an MX model that cannot be expanded to SX.
    """
    fun = _as_sx(model.dynamics_function, "model")
    x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    w, d = ca.SX.sym("w", model.nw), ca.SX.sym("d", model.nd)
    a = fun(x=x, u=u, w=w, d=d)["a"]
    return ca.Function("dyn", [x, u, w, d],
                       [a, ca.jacobian(a, x), ca.jacobian(a, d), ca.jacobian(a, w)],
                       ["x", "u", "w", "d"], ["a", "a_x", "a_d", "a_w"])


def measurement_sx(model: Model, name: str) -> ca.Function:
    """``x ↦ (h(x), ∂h/∂x)`` of measurement ``name`` as an SX function.

    Returns
    -------
    casadi.Function
        Input ``x``; outputs ``h, h_x``.

    Raises
    ------
    NotSymbolic
        For an MX measurement that cannot be expanded to SX.
    """
    fun = _as_sx(model.measurement_function(name), f"measurement {name!r}")
    x = ca.SX.sym("x", model.nx)
    h = fun(x=x)["h"]
    return ca.Function("meas", [x], [h, ca.jacobian(h, x)], ["x"], ["h", "h_x"])


class AxisEvaluation(NamedTuple):
    """``f`` and ``∂f/∂z`` at one axis point ``z = ẑ + t sᵢ vᵢ`` (``axis = -1``: the centre)."""

    kept: ca.SX
    """1 on a live axis (``sᵢ > 0``) and at the centre, else 0."""
    axis: int
    step: float
    point: ca.SX
    value: ca.SX
    jacobian: ca.SX


def axis_evaluations(evaluate: Callable[[ca.SX], tuple[ca.SX, ca.SX]], center: ca.SX,
                     axes: list[ca.SX], semi: ca.SX, m: int) -> list[AxisEvaluation]:
    """``f`` and its Jacobian at the centre and the ``2 m`` points of every semi-axis,
    in the order of :class:`setnmpc.linearization.AxisPoints`."""
    frac = [j / m for j in range(1, m + 1)]
    steps = frac + [-t for t in frac]
    f0, j0 = evaluate(center)
    out = [AxisEvaluation(ca.SX.ones(1), -1, 0.0, center, f0, j0)]
    for i in range(center.size1()):
        for t in steps:
            z = center + t * semi[i] * axes[i]
            f, jac = evaluate(z)
            out.append(AxisEvaluation(semi[i] > 0, i, t, z, f, jac))
    return out


def symbolic_fit(evaluate: Callable[[ca.SX], tuple[ca.SX, ca.SX]], center: ca.SX,
                 axes: list[ca.SX], semi: ca.SX, m: int, weight: float, k: int
                 ) -> tuple[ca.SX, ca.SX, ca.SX]:
    """``b, J, residual`` of :func:`setnmpc.linearization.fit_affine`, symbolically.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(z) -> (f (k,), ∂f/∂z (k, nz))``.
    center : casadi.SX
        ``ẑ``.
    axes : list of casadi.SX
        The unit directions ``vᵢ`` (columns of length ``nz``).
    semi : casadi.SX
        Their lengths ``sᵢ`` (exact zeros masked out).
    m : int
        Points per semi-axis.
    weight : float
        ``ω``, the weight of the Jacobians (0: values only, then the centre's
        Jacobian on zero-length axes).
    k : int
        Output dimension of ``f``.

    Returns
    -------
    b : casadi.SX, shape (k, 1)
    J : casadi.SX, shape (k, nz)
    residual : casadi.SX
        ``max_j ‖f(z_j) − b − J (z_j − ẑ)‖`` over the kept points.
    """
    evals = axis_evaluations(evaluate, center, axes, semi, m)
    return fit_from_evaluations(evals, center, axes, semi, m, weight, k)


def fit_from_evaluations(evals: list[AxisEvaluation], center: ca.SX, axes: list[ca.SX],
                         semi: ca.SX, m: int, weight: float, k: int
                         ) -> tuple[ca.SX, ca.SX, ca.SX]:
    """:func:`symbolic_fit` on the evaluations of :func:`axis_evaluations`.

    The closed form of :func:`setnmpc.linearization.fit_affine` (its Notes): the
    points are symmetric on orthogonal axes, so the normal equations are diagonal
    in the axis coordinates.
    """
    nz = center.size1()
    sum_t2 = float(2 * sum((j / m) ** 2 for j in range(1, m + 1)))
    f0, j0 = evals[0].value, evals[0].jacobian
    active = [semi[i] > 0 for i in range(nz)]
    count = 1 + 2 * m * sum(active) if nz else ca.SX(1)
    sigma = ca.mmax(semi) if nz else ca.SX(0)
    sigma = ca.if_else(sigma > 0, sigma, 1.0)
    # N = 1 + 2m·(live axes) distinct points; Σ_j f(z_j), Σ_j ∂f/∂z(z_j) and, per
    # axis, the moment Σ_t t f(ẑ + t sᵢ vᵢ)
    total_f, total_j = f0, j0
    g_cols = []
    for i in range(nz):
        on_axis = [e for e in evals if e.axis == i]
        moment = sum((e.step * e.value for e in on_axis[1:]), on_axis[0].step * on_axis[0].value)
        total_f += active[i] * sum((e.value for e in on_axis[1:]), on_axis[0].value)
        total_j += active[i] * sum((e.jacobian for e in on_axis[1:]), on_axis[0].jacobian)
        g_cols.append(moment)
    b = total_f / count                                   # b = mean_j f(z_j)
    # gᵢ = J vᵢ = [(sᵢ/σ²) Σ_t t f + ω² Σ_j ∂f/∂z vᵢ] / [sᵢ² Σ t²/σ² + ω² N]; with ω = 0
    # a zero-length axis takes the centre's derivative (the limit ω → 0⁺)
    cols = []
    for i, moment in enumerate(g_cols):
        value_num = semi[i] / sigma**2 * moment
        value_den = semi[i] ** 2 * sum_t2 / sigma**2
        if weight > 0.0:
            w2 = weight**2
            g = (value_num + w2 * ca.mtimes(total_j, axes[i])) / (value_den + w2 * count)
        else:
            safe = ca.if_else(active[i], value_den, 1.0)
            g = ca.if_else(active[i], value_num / safe, ca.mtimes(j0, axes[i]))
        cols.append(g)
    jac = sum((ca.mtimes(g, axes[i].T) for i, g in enumerate(cols)), ca.SX.zeros(k, nz))
    # the residual max_j ‖f(z_j) − b − J (z_j − ẑ)‖ over the kept points
    resid = [e.kept * ca.norm_2(e.value - b - ca.mtimes(jac, e.point - center)) for e in evals]
    return b, jac, ca.mmax(ca.vertcat(*resid))


#: Inputs of :func:`prediction_node`, in its positional order.
NODE_INPUTS = ("c", "X", "C", "V", "s", "s_d", "d_hat", "V_D", "D", "C_w", "u")
#: Outputs of :func:`prediction_node`, in its positional order.
NODE_OUTPUTS = ("c_next", "X_next", "C_next", "A", "B_d", "B_w", "residual")
#: The inputs of :func:`prediction_node` that are the same for every set of a batch.
SHARED_NAMES = ("d_hat", "V_D", "D", "C_w")
#: How many they are: the trailing inputs of the node before ``u``, which the planner's
#: level kernel (whose children function ends with them) maps as shared.
SHARED_INPUTS = len(SHARED_NAMES)


def prediction_node(model: Model, m: int, weight: float) -> ca.Function:
    """The prediction of one set as a CasADi function (the module's steps 1–4).

    Parameters
    ----------
    model : Model
        ``x⁺ = a(x, u, w, d)``.
    m : int
        Points per semi-axis.
    weight : float
        ``ω``.

    Returns
    -------
    casadi.Function
        Inputs :data:`NODE_INPUTS`: ``c, X, C, V, s, s_d, d_hat, V_D, D, C_w, u``
        (matrices as column-major vectors; ``V``, ``V_D`` the unit axes of ``X``
        and ``D`` column by column, ``s``, ``s_d`` their semi-axes); outputs
        :data:`NODE_OUTPUTS`: ``c_next, X_next, C_next, A, B_d, B_w, residual``.

    Raises
    ------
    NotSymbolic
        For an MX model that cannot be expanded to SX.
    """
    n, nd, nw = model.nx, model.nd, model.nw
    dyn = dynamics_sx(model)
    sizes = dict(c=n, X=n * n, C=n * n, V=n * n, s=n, s_d=nd, d_hat=nd, V_D=nd * nd,
                 D=nd * nd, C_w=nw * nw, u=model.nu)
    sym = {name: ca.SX.sym(name, sizes[name]) for name in NODE_INPUTS}
    x_mat, cov = ca.reshape(sym["X"], n, n), ca.reshape(sym["C"], n, n)
    vec, d_vec = ca.reshape(sym["V"], n, n), ca.reshape(sym["V_D"], nd, nd)
    d_shape, c_w = ca.reshape(sym["D"], nd, nd), ca.reshape(sym["C_w"], nw, nw)
    # step 1: the unit axes of the joint ellipsoid blkdiag(X, D), block by block
    axes = [ca.vertcat(vec[:, i], ca.DM.zeros(nd)) for i in range(n)]
    axes += [ca.vertcat(ca.DM.zeros(n), d_vec[:, j]) for j in range(nd)]
    w0 = ca.DM.zeros(nw)

    def evaluate(z: ca.SX) -> tuple[ca.SX, ca.SX]:
        # step 2: a(x, u, 0, d) and [∂a/∂x, ∂a/∂d] at a joint point z = (x, d)
        out = dyn(x=z[:n], u=sym["u"], w=w0, d=z[n:])
        return out["a"], ca.horzcat(out["a_x"], out["a_d"])

    # step 3: a ≈ b + A (x − c) + B_d (d − d̂), the weighted least-squares fit
    b, jac, resid = symbolic_fit(evaluate, ca.vertcat(sym["c"], sym["d_hat"]), axes,
                                 ca.vertcat(sym["s"], sym["s_d"]), m, float(weight), n)
    a_mat, b_d = jac[:, :n], jac[:, n:]
    b_w = dyn(x=sym["c"], u=sym["u"], w=w0, d=sym["d_hat"])["a_w"]
    # step 4: C⁺ = A C Aᵀ + B_w C_w B_wᵀ and X⁺ = outer(A X Aᵀ ⊕ B_d D B_dᵀ)
    cov_next = sandwich(a_mat, cov) + sandwich(b_w, c_w)
    shape_next = minkowski_trace(sandwich(a_mat, x_mat), sandwich(b_d, d_shape))
    outs = dict(c_next=b, X_next=ca.vec(shape_next), C_next=ca.vec(cov_next),
                A=ca.vec(a_mat), B_d=ca.vec(b_d), B_w=ca.vec(b_w), residual=resid)
    return ca.Function("setnmpc_predict", [sym[k] for k in NODE_INPUTS],
                       [ca.densify(outs[k]) for k in NODE_OUTPUTS],
                       list(NODE_INPUTS), list(NODE_OUTPUTS))
