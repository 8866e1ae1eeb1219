r"""The ellipsoid-to-wall distance as a second-order cone program.

For ``E = {c + L v : ‖v‖ ≤ 1}`` (``L Lᵀ = X`` from an eigendecomposition) and a
convex wall ``W = {y : A y ≤ b, A_eq y = b_eq}``

.. math::

    d(E, W) = \min_{v, y, t} \; t \quad \text{s.t.} \quad
    \|c + L v - y\| \le t, \;\; \|v\| \le 1, \;\; y \in W .

Each item is solved in its own frame, centred and scaled (:meth:`DistanceSOCP.solve`):
with ``y = c + s y'`` and ``x = c + s x'`` the problem becomes
``min t'`` s.t. ``‖L' v − y'‖ ≤ t'``, ``‖v‖ ≤ 1``, ``A y' ≤ (b − A c)/s``,
``A_eq y' = (b_eq − A_eq c)/s`` with ``L' = L/s`` and ``d = s t'``, whose data are of
order one whatever the size and position of ``E``, so Clarabel's absolute
tolerances mean the same thing at every scale.

The problem is built **once per wall, batch size and thread** with cvxpy
Parameters (``L'`` and the wall's right-hand sides are parameters, its normals
constant), so it is DPP: a new batch of ellipsoids only updates parameter values,
and cvxpy re-uses its compiled cone program. A thread gets its own cached problems
(cvxpy Parameters are shared state). The batched form stacks ``B`` independent copies,
``min Σᵢ tᵢ``, which is block separable, so its optimum is every copy's optimum;
batches are padded to one of :data:`BATCH_SIZES` so only a few sizes compile.
The solver is Clarabel.
"""

from __future__ import annotations

import threading
import warnings
import weakref
from dataclasses import dataclass

import numpy as np

from setnmpc.ellipsoid import RANK_RTOL
from setnmpc.errors import InvalidTypeError
from setnmpc.validation import as_int

from .geometry import Wall

#: Batch sizes the batched SOCP is compiled for; larger batches are chunked into
#: blocks of the largest. cvxpy's first compile grows faster than linearly with the
#: size (measured: 0.05 s at 256, 3 s at 1024 for a 2-D segment) while the solve
#: time per distance does not improve beyond ~256.
BATCH_SIZES = (1, 8, 64, 256)

#: Clarabel settings: tighter than the defaults so the reference is good to ~1e-9.
#: Iterative refinement is off: on these tiny well-scaled blocks it changed no
#: distance by more than 1e-14 but cost ~40% of the solve time (measured, B = 1024).
CLARABEL_SETTINGS = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9,
                     "max_iter": 100, "iterative_refinement_enable": False}

#: Cap on the inequality right-hand sides in an item's frame, in units of the row
#: norm. Every optimal pair has ``‖y'‖ ≤ 2`` there (:meth:`DistanceSOCP.frames`), so any
#: cap above 2 keeps every optimum. Without a cap a far facet's ``rhs'`` grows as
#: ``1/s`` (1e6 for a point 1e-6 from the wall), and Clarabel's residuals are relative
#: to ``‖b‖``. Measured on 45 batches of 256 random cases (the 3-D box and 2-D walls of
#: ``tests/test_distance_random.py``), batches left "optimal_inaccurate": no cap 21,
#: cap 4 13, cap 1e2 2, cap 1e3 1–2 (the uncentred formulation: 6).
RHS_CAP = 1e3

#: Fixed-point steps of :func:`polish_pairs` after each solve (one or two suffice).
POLISH_STEPS = 4

EPS = float(np.finfo(float).eps)

__all__ = ["BATCH_SIZES", "POLISH_STEPS", "RHS_CAP", "DistanceSOCP", "SOCPResult", "batch_sqrt",
           "distance_socp", "polish_pairs"]


def batch_sqrt(shapes: np.ndarray, return_min_eigenvalue: bool = False) -> tuple[np.ndarray, ...]:
    """Eigendecomposition square roots of a stack of PSD matrices.

    Parameters
    ----------
    shapes : ndarray, shape (B, k, k)
        Symmetric PSD shape matrices ``Xᵢ``.

    Returns
    -------
    semi_axes : ndarray, shape (B, k)
        ``√λ`` (eigenvalues below ``RANK_RTOL·λ_max`` set to zero, as in
        :class:`setnmpc.Ellipsoid`).
    axes : ndarray, shape (B, k, k)
        Orthonormal eigenvectors as columns.
    sqrt : ndarray, shape (B, k, k)
        ``Lᵢ = Vᵢ diag(√λᵢ)`` with ``Lᵢ Lᵢᵀ = Xᵢ``.
    min_eigenvalue : ndarray, shape (B,)
        Only with ``return_min_eigenvalue``: the smallest eigenvalue before clipping
        (for PSD checks without a second decomposition).
    """
    val, vec = np.linalg.eigh(0.5 * (shapes + np.swapaxes(shapes, 1, 2)))
    low = val[:, 0].copy()
    val = np.clip(val, 0.0, None)
    cut = RANK_RTOL * val[:, -1:]
    val = np.where(val > cut, val, 0.0)
    semi = np.sqrt(val)
    if return_min_eigenvalue:
        return semi, vec, vec * semi[:, None, :], low
    return semi, vec, vec * semi[:, None, :]


@dataclass(frozen=True)
class SOCPResult:
    """Solution of a batched distance SOCP.

    Attributes
    ----------
    distances : ndarray, shape (B,)
        ``‖x − y‖`` of the returned (feasibility-restored) points.
    ellipsoid_points, wall_points : ndarray, shape (B, k)
        ``x = c + L v/max(1, ‖v‖)`` from the solver's ``v`` and ``y = P_W(x)``, then
        shortened by :func:`polish_pairs`.
    status : str
        cvxpy's status string for the whole batch (``"optimal"``, ``"optimal_inaccurate"``, ...).
    """

    distances: np.ndarray
    ellipsoid_points: np.ndarray
    wall_points: np.ndarray
    status: str


class DistanceSOCP:
    r"""The distance SOCP for one convex wall and a fixed batch size.

    Parameters
    ----------
    wall : Wall
        A convex wall (not a :class:`~formulations.geometry.Walls` union).
    batch_size : int
        Number of stacked independent copies ``B``.

    Raises
    ------
    TypeError
        If ``wall`` is not a convex :class:`Wall`.

    Notes
    -----
    The compiled problem is the one of item ``i`` in its own frame
    ``y = cᵢ + sᵢ y'`` (see :meth:`frames`):

    .. math::

        \min \sum_i t'_i \quad \text{s.t.} \quad \|L'_i v_i - y'_i\| \le t'_i, \;
        \|v_i\| \le 1, \; A y'_i \le r_i, \; A_{eq} y'_i = r^{eq}_i ,

    with the parameters ``L'ᵢ = Lᵢ/sᵢ``, ``rᵢ = min((b − A cᵢ)/sᵢ, R‖a‖)`` and
    ``rᵢ^eq = (b_eq − A_eq cᵢ)/sᵢ`` (``R`` = :data:`RHS_CAP`).
    """

    def __init__(self, wall: Wall, batch_size: int = 1) -> None:
        import cvxpy as cp

        if not isinstance(wall, Wall) or len(wall.members) != 1 or wall.members[0] is not wall:
            raise InvalidTypeError("wall must be one convex Wall (solve unions member by member)",
                                   argument='wall')
        k, n = wall.dim, as_int(batch_size, "batch_size", minimum=1)
        self.wall, self.batch_size, self.dim = wall, n, k
        # sqrt_flat[i, a*k + j] = L'_i[a, j]; L'_i v_i = (sqrt_flat ∘ (V R)) S.
        self.sqrt_flat = cp.Parameter((n, k * k), name="sqrt")
        self.v = cp.Variable((n, k), name="v")
        self.y = cp.Variable((n, k), name="y")
        self.t = cp.Variable(n, name="t")
        rep = np.zeros((k, k * k))
        summ = np.zeros((k * k, k))
        for a in range(k):
            for j in range(k):
                rep[j, a * k + j] = 1.0
                summ[a * k + j, a] = 1.0
        lv = cp.multiply(self.sqrt_flat, self.v @ rep) @ summ
        cons: list[cp.Constraint] = [cp.SOC(self.t, lv - self.y, axis=1),
                                     cp.SOC(np.ones(n), self.v, axis=1)]
        self._rhs: list[tuple[cp.Parameter, np.ndarray, np.ndarray, bool]] = []
        for (a_mat, b_vec), equal in ((wall.inequalities, False), (wall.equalities, True)):
            if len(a_mat):
                rhs = cp.Parameter((n, len(b_vec)), name="rhs_eq" if equal else "rhs")
                self._rhs.append((rhs, np.asarray(a_mat, dtype=float),
                                  np.asarray(b_vec, dtype=float), equal))
                lhs = self.y @ np.asarray(a_mat).T
                cons.append(lhs == rhs if equal else lhs <= rhs)
        self.problem = cp.Problem(cp.Minimize(cp.sum(self.t)), cons)

    def frames(self, centers: np.ndarray, sqrts: np.ndarray) -> np.ndarray:
        r"""The scale ``sᵢ`` of each item's frame ``y = cᵢ + sᵢ y'``.

        Parameters
        ----------
        centers : ndarray, shape (B, k)
        sqrts : ndarray, shape (B, k, k)

        Returns
        -------
        ndarray, shape (B,)
            ``sᵢ = max(‖Lᵢ‖_F, ‖cᵢ − P_W(cᵢ)‖, maxⱼ (aⱼᵀcᵢ − bⱼ)₊, ‖A_eq cᵢ − b_eq‖_∞)``,
            or 1 where that is 0 (a point ellipsoid on the wall: the distance is 0
            in any frame).

        Notes
        -----
        ``‖L'‖₂ ≤ ‖L‖_F/s ≤ 1`` and ``d' = d/s ≤ dist(c, W)/s ≤ 1`` (``c ∈ E``), so
        every optimal pair has ``‖x'‖ ≤ 1``, ``‖y'‖ ≤ 2``: the data and the solution
        are of order one. The residual terms are 0 in exact arithmetic (they are
        bounded by ``dist(c, W)``); they keep ``r ≥ −1`` and ``|r^eq| ≤ 1`` when
        :meth:`Wall.project` rounds.
        """
        c = np.asarray(centers, dtype=float)
        scale = np.maximum(np.linalg.norm(sqrts, axis=(1, 2)),
                           np.linalg.norm(c - self.wall.project(c), axis=1))
        for _, a_mat, b_vec, equal in self._rhs:
            resid = c @ a_mat.T - b_vec
            scale = np.maximum(scale, np.max(np.abs(resid) if equal else resid, axis=1))
        return np.where(scale > 0, scale, 1.0)

    def solve(self, centers: np.ndarray, sqrts: np.ndarray, **settings: object) -> SOCPResult:
        r"""Solve for ``B`` ellipsoids ``(cᵢ, Lᵢ)``; ``settings`` override Clarabel's.

        Parameters
        ----------
        centers : ndarray, shape (B, k)
        sqrts : ndarray, shape (B, k, k)
            Square roots ``Lᵢ`` (from :func:`batch_sqrt`), ``B == batch_size``.
        **settings
            Clarabel settings, on top of :data:`CLARABEL_SETTINGS`.

        Returns
        -------
        SOCPResult

        Notes
        -----
        Every item is solved in its frame ``y = cᵢ + sᵢ y'`` (:meth:`frames`); the
        inequality right-hand sides are capped at ``R‖aⱼ‖`` (:data:`RHS_CAP`), which
        keeps every pair with ``‖y'‖ ≤ R`` feasible and so every optimum. The
        returned pair is built in the original coordinates: ``x = c + L v/max(1, ‖v‖)``
        and ``y = P_W(x)`` on the original wall, ``d = ‖x − y‖``.
        """
        import cvxpy as cp

        n, k = self.batch_size, self.dim
        centers = np.asarray(centers, dtype=float)
        sqrts = np.asarray(sqrts, dtype=float)
        scale = self.frames(centers, sqrts)
        self.sqrt_flat.value = (sqrts / scale[:, None, None]).reshape(n, k * k)
        for rhs, a_mat, b_vec, equal in self._rhs:
            local = (b_vec - centers @ a_mat.T) / scale[:, None]
            if not equal:
                local = np.minimum(local, RHS_CAP * np.linalg.norm(a_mat, axis=1))
            rhs.value = local
        opts = {**CLARABEL_SETTINGS, **settings}
        try:
            with warnings.catch_warnings():
                # The status is returned and folded by the caller; no console noise.
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=cp.CLARABEL, **opts)
        except cp.error.SolverError:
            return SOCPResult(np.full(n, np.nan), np.full((n, k), np.nan),
                              np.full((n, k), np.nan), "solver_error")
        status = str(self.problem.status)
        if self.v.value is None or self.y.value is None:
            # no numbers: never let an "optimal" status vouch for NaN
            if status in ("optimal", "optimal_inaccurate"):
                status = "solver_error"
            nan = np.full((n, k), np.nan)
            return SOCPResult(np.full(n, np.nan), nan, nan.copy(), status)
        v = self.v.value
        v = v / np.maximum(1.0, np.linalg.norm(v, axis=1))[:, None]
        x = centers + np.einsum("bij,bj->bi", sqrts, v)
        # the wall point nearest to the solver's ellipsoid point: a feasible pair at
        # least as close as the solver's own (exactly 0 when x lies in W)
        y = self.wall.project(x)
        x, y, dist = polish_pairs(centers, sqrts, x, y, self.wall)
        return SOCPResult(dist, x, y, status)


def polish_pairs(centers: np.ndarray, sqrts: np.ndarray, x: np.ndarray, y: np.ndarray,
                 wall: Wall, steps: int = POLISH_STEPS) -> tuple[np.ndarray, ...]:
    r"""Shorten feasible pairs ``xᵢ ∈ Eᵢ``, ``yᵢ = P_W(xᵢ)`` by the closest-pair fixed point.

    Parameters
    ----------
    centers : ndarray, shape (B, k)
    sqrts : ndarray, shape (B, k, k)
        ``Lᵢ`` with ``Lᵢ Lᵢᵀ = Xᵢ``.
    x, y : ndarray, shape (B, k)
        A feasible pair per item (``y = P_W(x)``).
    wall : Wall
        The convex wall.
    steps : int
        Iterations at most.

    Returns
    -------
    x, y : ndarray, shape (B, k)
        The pairs, each replaced only where a step shortened it.
    distances : ndarray, shape (B,)
        ``‖xᵢ − yᵢ‖``.

    Notes
    -----
    With ``a = (y − x)/‖y − x‖`` one step takes the support point of ``E`` along
    ``a`` and its projection,

    .. math::

        x' = c + \frac{L L^T a}{\|L^T a\|}, \qquad y' = P_W(x') ,

    and keeps ``(x', y')`` where ``‖x' − y'‖ < ‖x − y‖``; an item stops once a step
    gains no more than round-off. A fixed point is a closest pair (the hyperplane
    ``{aᵀz = aᵀx}`` supports ``E`` and ``y = P_W(x)`` puts ``W`` beyond
    ``{aᵀz = aᵀy}``), and every kept pair is feasible, so the distance stays an upper
    bound of the exact one. Where the closest wall point lies inside a face, one
    or two steps take the SOCP's interior-point error (up to ~1e-9 of the frame
    scale near contact) down to round-off; towards a vertex of ``W`` close to ``E``
    the step overshoots and is refused, and the SOCP's pair stays. Items at
    distance 0, or with ``Lᵀa = 0`` (``E`` flat across ``a``), keep their pair.
    """
    x, y = np.array(x, dtype=float), np.array(y, dtype=float)
    dist = np.linalg.norm(x - y, axis=1)
    todo = np.flatnonzero(dist > 0)
    for _ in range(steps):
        a = (y[todo] - x[todo]) / dist[todo, None]
        lta = np.einsum("bji,bj->bi", sqrts[todo], a)
        size = np.linalg.norm(lta, axis=1)
        keep = size > 0
        todo, lta, size = todo[keep], lta[keep], size[keep]
        if todo.size == 0:
            break
        x_new = centers[todo] + np.einsum("bij,bj->bi", sqrts[todo], lta) / size[:, None]
        y_new = wall.project(x_new)
        d_new = np.linalg.norm(x_new - y_new, axis=1)
        gain = dist[todo] - d_new
        better = gain > 0
        done = todo[better]
        x[done], y[done], dist[done] = x_new[better], y_new[better], d_new[better]
        # go on only where the step gained more than the round-off of the pair
        noise = 8.0 * EPS * (np.max(np.abs(x_new), axis=1) + np.max(np.abs(y_new), axis=1))
        todo = todo[(gain > noise) & (d_new > 0)]
    return x, y, dist


_LOCAL = threading.local()


def distance_socp(wall: Wall, batch_size: int = 1) -> DistanceSOCP:
    """This thread's cached :class:`DistanceSOCP` for ``wall`` and ``batch_size``.

    Built on first use; every thread has its own, because a solve writes the
    problem's Parameters.
    """
    cache: weakref.WeakKeyDictionary[Wall, dict[int, DistanceSOCP]] | None = getattr(
        _LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = weakref.WeakKeyDictionary()
    per_wall = cache.setdefault(wall, {})
    if batch_size not in per_wall:
        per_wall[batch_size] = DistanceSOCP(wall, batch_size)
    return per_wall[batch_size]
