r"""The distance from a structured mean set to a wall: closed forms and an SOCP.

For the ellipsotope ``M = {c + G ξ + Σ_j L_j v_j : ‖ξ‖_∞ ≤ 1, ‖v_j‖ ≤ 1}``
(:class:`setnmpc.Ellipsotope`) and a convex wall ``W = {y : A y ≤ b, A_eq y = b_eq}``

.. math::

    d(M, W) = \min_{ξ, v, y, t} \; t \quad \text{s.t.} \quad
    \|c + G ξ + \textstyle\sum_j L_j v_j - y\| \le t, \;\;
    -1 \le ξ \le 1, \;\; \|v_j\| \le 1, \;\; y \in W,

a second-order cone program with ``ξ`` and every ``v_j`` as variables (cvxpy,
solved by Clarabel). Half-planes and lines have closed forms from the support
function ``h``: with the wall's unit normal ``n`` and offset ``b``,

    half-plane ``{nᵀy ≤ b}``:  ``d = max(0, −h(−n) − b)``  (``−h(−n) = min_{x∈M} nᵀx``),
    line ``{nᵀy = b}``:        ``d = max(0, −h(−n) − b, b − h(n))``.
"""

from __future__ import annotations

import numpy as np

from setnmpc import Ellipsotope
from setnmpc.errors import InvalidTypeError, SolverError

from .geometry import HALFSPACE, HYPERPLANE
from .wall_base import Wall

#: Clarabel settings of the structured SOCP (as tight as the ellipsoidal reference's).
CLARABEL_SETTINGS = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
                     "max_iter": 200}


def structured_closed_form(mean_set: Ellipsotope, wall: Wall) -> float | None:
    """``d(M, W)`` in closed form for a half-plane or a line, else ``None``.

    Parameters
    ----------
    mean_set : Ellipsotope
        ``M`` (of the wall's dimension).
    wall : Wall
        One convex wall.

    Returns
    -------
    float or None
        The formulas of the module notes; ``None`` for other walls.
    """
    caps = wall.capabilities
    kind = HALFSPACE if HALFSPACE in caps else (HYPERPLANE if HYPERPLANE in caps else None)
    if kind is None:
        return None
    n: np.ndarray = np.asarray(wall.normal, dtype=np.float64)  # type: ignore[attr-defined]
    b = float(wall.offset)                        # type: ignore[attr-defined]
    low = -float(mean_set.support(-n))
    if kind == HALFSPACE:
        return max(0.0, low - b)
    return max(0.0, low - b, b - float(mean_set.support(n)))


def structured_socp(mean_set: Ellipsotope, wall: Wall) -> tuple[float, np.ndarray, np.ndarray]:
    """``d(M, W)`` from the SOCP of the module notes, with a closest pair.

    The problem is scaled like the ellipsoidal reference (``formulations.distance``):
    centred at ``c`` and divided by ``s = max(Σ‖blocks‖_F, dist(c, W))``.

    Parameters
    ----------
    mean_set : Ellipsotope
        ``M``.
    wall : Wall
        One convex wall (a union is solved member by member by the caller).

    Returns
    -------
    distance : float
    x, y : numpy.ndarray
        Points of ``M`` and ``W`` with ``‖x − y‖`` = the distance (to solver accuracy).

    Raises
    ------
    SolverError
        When Clarabel does not report an optimal solution.
    """
    import cvxpy as cp

    if not isinstance(mean_set, Ellipsotope):
        raise InvalidTypeError(f"mean_set must be an Ellipsotope, got {type(mean_set).__name__}",
                               argument="mean_set")
    if not isinstance(wall, Wall) or len(wall.members) != 1:
        raise InvalidTypeError("wall must be one convex Wall", argument="wall")
    c = mean_set.center
    gens, terms = mean_set.generators, mean_set.terms
    scale = max(float(np.abs(gens).sum()) + sum(float(np.linalg.norm(t)) for t in terms),
                float(np.linalg.norm(c - wall.project(c[None])[0])), 1e-300)
    y = cp.Variable(c.size)
    t = cp.Variable()
    expr = 0
    cons: list[cp.Constraint] = []
    if gens.shape[1]:
        xi = cp.Variable(gens.shape[1])
        expr = expr + (gens / scale) @ xi
        cons += [xi <= 1, xi >= -1]
    for root in terms:
        v = cp.Variable(root.shape[1])
        expr = expr + (root / scale) @ v
        cons.append(cp.norm(v, 2) <= 1)
    cons.append(cp.norm(expr - y, 2) <= t)
    a_mat, b_vec = wall.inequalities
    if len(a_mat):
        cons.append(np.asarray(a_mat) @ y <= (np.asarray(b_vec) - np.asarray(a_mat) @ c) / scale)
    e_mat, e_vec = wall.equalities
    if len(e_mat):
        cons.append(np.asarray(e_mat) @ y == (np.asarray(e_vec) - np.asarray(e_mat) @ c) / scale)
    prob = cp.Problem(cp.Minimize(t), cons)
    prob.solve(solver=cp.CLARABEL, **CLARABEL_SETTINGS)
    if prob.status != cp.OPTIMAL:
        raise SolverError(f"the structured distance SOCP ended {prob.status!r}, not optimal",
                          status=str(prob.status), method="socp",
                          solver="CLARABEL (via cvxpy)")
    x_val = c + scale * np.asarray(expr.value if hasattr(expr, "value") else 0.0, dtype=float)
    y_val = c + scale * np.asarray(y.value, dtype=float)
    return float(max(scale * float(t.value), 0.0)), x_val, y_val  # type: ignore[arg-type]
