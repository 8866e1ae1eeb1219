r"""The ellipsoid-to-wall distance as a second-order cone program.

For ``E = {c + L v : ‖v‖ ≤ 1}`` (``L Lᵀ = X`` from an eigendecomposition) and a
convex wall ``W = {y : A y ≤ b, A_eq y = b_eq}``

.. math::

    d(E, W) = \min_{v, y, t} \; t \quad \text{s.t.} \quad
    \|c + L v - y\| \le t, \;\; \|v\| \le 1, \;\; y \in W .

The problem is built **once per wall, batch size and thread** with cvxpy
Parameters (``c``, ``L`` and the wall's right-hand sides are parameters, its normals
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

from setnmpc._validation import as_int
from setnmpc.ellipsoid import RANK_RTOL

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

__all__ = ["BATCH_SIZES", "DistanceSOCP", "SOCPResult", "batch_sqrt", "distance_socp"]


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
        ``x = c + L v/max(1, ‖v‖)`` and the projection onto ``W`` of the solver's ``y``.
    status : str
        cvxpy's status string for the whole batch (``"optimal"``, ``"optimal_inaccurate"``, ...).
    """

    distances: np.ndarray
    ellipsoid_points: np.ndarray
    wall_points: np.ndarray
    status: str


class DistanceSOCP:
    """The distance SOCP for one convex wall and a fixed batch size.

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
    """

    def __init__(self, wall: Wall, batch_size: int = 1) -> None:
        import cvxpy as cp

        if not isinstance(wall, Wall) or len(wall.members) != 1 or wall.members[0] is not wall:
            raise TypeError("wall must be one convex Wall (solve unions member by member)")
        k, n = wall.dim, as_int(batch_size, "batch_size", minimum=1)
        self.wall, self.batch_size, self.dim = wall, n, k
        self.center = cp.Parameter((n, k), name="center")
        # sqrt_flat[i, a*k + j] = L_i[a, j]; L_i v_i = (sqrt_flat ∘ (V R)) S.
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
        cons: list[cp.Constraint] = [cp.SOC(self.t, self.center + lv - self.y, axis=1),
                cp.SOC(np.ones(n), self.v, axis=1)]
        self._rhs: list[tuple[cp.Parameter, np.ndarray, np.ndarray, bool]] = []
        for (a_mat, b_vec), equal in ((wall.inequalities, False), (wall.equalities, True)):
            if len(a_mat):
                rhs = cp.Parameter((n, len(b_vec)), name="rhs_eq" if equal else "rhs")
                self._rhs.append((rhs, np.asarray(a_mat), np.asarray(b_vec), equal))
                lhs = self.y @ np.asarray(a_mat).T
                cons.append(lhs == rhs if equal else lhs <= rhs)
        self.problem = cp.Problem(cp.Minimize(cp.sum(self.t)), cons)

    def solve(self, centers: np.ndarray, sqrts: np.ndarray, **settings: object) -> SOCPResult:
        """Solve for ``B`` ellipsoids ``(cᵢ, Lᵢ)``; ``settings`` override Clarabel's.

        Parameters
        ----------
        centers : ndarray, shape (B, k)
        sqrts : ndarray, shape (B, k, k)
            Square roots ``Lᵢ`` (from :func:`batch_sqrt`), ``B == batch_size``.
        """

        import cvxpy as cp

        n, k = self.batch_size, self.dim
        self.center.value = centers
        self.sqrt_flat.value = sqrts.reshape(n, k * k)
        for rhs, _, b_vec, _ in self._rhs:
            rhs.value = np.broadcast_to(b_vec, (n, b_vec.size))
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
            nan = np.full((n, k), np.nan)
            return SOCPResult(np.full(n, np.nan), nan, nan.copy(), status)
        v = self.v.value
        v = v / np.maximum(1.0, np.linalg.norm(v, axis=1))[:, None]
        x = centers + np.einsum("bij,bj->bi", sqrts, v)
        # the wall point nearest to the solver's ellipsoid point: a feasible pair at
        # least as close as the solver's own (exactly 0 when x lies in W)
        y = self.wall.project(x)
        return SOCPResult(np.linalg.norm(x - y, axis=1), x, y, status)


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
