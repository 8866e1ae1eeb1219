"""Convex polygons and bounded polytopes ``{A y ≤ b}`` as walls."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from itertools import combinations
from typing import Any, cast
from weakref import WeakKeyDictionary

import numpy as np
from numpy.typing import ArrayLike

from setnmpc.errors import DimensionError, InvalidInputError
from setnmpc.validation import as_matrix, as_vector

from .wall_base import GEOMETRY_RTOL, INEQUALITIES, VERTICES, Wall, _as_points

#: Feasibility slack of a face candidate in :meth:`Polygon.project`, relative to the
#: magnitudes of the point and the vertices: round-off level (≈ 4500 ε), far below
#: :data:`GEOMETRY_RTOL`, so an infeasible candidate changes a distance by at most
#: ~1e-12 of the coordinates' size.
PROJECT_RTOL = 1e-12


def _chebyshev(a: np.ndarray, b: np.ndarray) -> Any:
    r"""The Chebyshev centre LP ``max r`` s.t. ``aᵢᵀz + r ≤ bᵢ`` (unit rows ``aᵢ``).

    Parameters
    ----------
    a : ndarray, shape (m, k)
    b : ndarray, shape (m,)

    Returns
    -------
    scipy.optimize.OptimizeResult
        ``x = (z, r)``: the centre and radius of the largest inscribed ball (``r < 0``
        when the set is empty).
    """
    from scipy.optimize import linprog

    k = a.shape[1]
    return linprog(np.r_[np.zeros(k), -1.0], A_ub=np.column_stack([a, np.ones(len(a))]),
                   b_ub=b, bounds=[(None, None)] * (k + 1), method="highs")


class Polygon(Wall):
    """A convex polygon (2-D, from vertices) or a bounded polytope ``{A y ≤ b}`` (any dim).

    Parameters
    ----------
    vertices : array_like, shape (m, 2)
        Vertices of a convex polygon in order (either orientation), ``m ≥ 3``.

    Raises
    ------
    ValueError
        If the vertices are not 2-D, fewer than three, repeated, collinear, or do
        not form a convex simple polygon; or hold NaN/inf.

    Notes
    -----
    Vertices are stored counter-clockwise. Edge ``j`` runs from ``v_j`` to
    ``v_{j+1}``; its outward unit normal is ``n_j = R(−90°)(v_{j+1} − v_j)/‖·‖`` and
    the polygon is ``{y : n_jᵀ y ≤ n_jᵀ v_j ∀ j}``.
    """

    def __init__(self, vertices: object) -> None:
        v = as_matrix(vertices, "vertices")
        if v.shape[1] != 2:
            raise InvalidInputError("vertices must have shape (m, 2); use "
                                    "Polygon.from_inequalities "
                                    f"for other dimensions, got shape {v.shape}",
                                    argument='vertices')
        if v.shape[0] < 3:
            raise InvalidInputError(f"vertices must hold at least 3 points, got {v.shape[0]}",
                                    argument='vertices')
        edges = np.roll(v, -1, axis=0) - v
        lengths = np.linalg.norm(edges, axis=1)
        scale = float(np.max(np.abs(v - v.mean(axis=0)))) or 1.0
        if np.any(lengths <= GEOMETRY_RTOL * scale):
            raise InvalidInputError("vertices must be distinct (found a zero-length edge)",
                                    argument='vertices')
        cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(
            edges, -1, axis=0)[:, 0]
        area2 = float(np.sum(v[:, 0] * np.roll(v, -1, axis=0)[:, 1]
                             - v[:, 1] * np.roll(v, -1, axis=0)[:, 0]))
        if abs(area2) <= GEOMETRY_RTOL * scale**2:
            raise InvalidInputError("vertices are collinear: the polygon has zero area",
                                    argument='vertices')
        sign = np.sign(area2)
        tol = GEOMETRY_RTOL * scale**2
        turns = np.arctan2(sign * cross, np.einsum("ij,ij->i", edges, np.roll(edges, -1, axis=0)))
        if np.any(sign * cross < -tol) or abs(float(np.sum(turns)) - 2 * np.pi) > 1e-6:
            raise InvalidInputError("vertices must form a convex polygon (listed in order, "
                                    "no reflex angle, no self-intersection)", argument='vertices')
        if sign < 0:
            v = v[::-1].copy()
        self._init(v, *self._edge_inequalities(v))

    @staticmethod
    def _edge_inequalities(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        edges = np.roll(v, -1, axis=0) - v
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return normals, np.einsum("ij,ij->i", normals, v)

    def _init(self, vertices: np.ndarray, a: np.ndarray, b: np.ndarray) -> None:
        self.vertices = vertices
        self.normals = a
        self.offsets = b
        self.dim = vertices.shape[1]

    @classmethod
    def from_inequalities(cls, A: object, b: object) -> Polygon:
        """The bounded, full-dimensional polytope ``{y : A y ≤ b}`` in any dimension.

        Parameters
        ----------
        A : array_like, shape (m, k)
        b : array_like, shape (m,)

        Raises
        ------
        ValueError
            If a row of ``A`` is zero, the sizes disagree, the set is empty,
            unbounded or has no interior, or the data hold NaN/inf; an empty ``A``
            is a :class:`~setnmpc.DimensionError` naming it.
        """
        from scipy.optimize import linprog
        from scipy.spatial import HalfspaceIntersection

        a = as_matrix(A, "A")
        if a.size == 0:
            raise DimensionError(f"A must hold at least one inequality of k >= 1 columns, got "
                                 f"shape {a.shape}", argument="A")
        bb = as_vector(b, "b", dim=a.shape[0])
        norms = np.linalg.norm(a, axis=1)
        if np.any(norms == 0.0):
            raise InvalidInputError("A must have no zero rows", argument="A")
        a, bb = a / norms[:, None], bb / norms
        k = a.shape[1]
        # HiGHS's tolerances are absolute (~1e-7), so the LPs run in a frame where the
        # data are of order one, y = origin + unit·z with unit = max|b − A origin|:
        # first about 0, then about that frame's Chebyshev centre (a polytope of
        # size 1e-9, or of size 1 at 1e6, is analysed as well as the unit box).
        origin, unit = np.zeros(k), float(np.max(np.abs(bb))) or 1.0
        res = _chebyshev(a, bb / unit)
        if res.status == 0 and res.x is not None:
            origin = unit * res.x[:k]
            unit = float(np.max(np.abs(bb - a @ origin))) or 1.0
            res = _chebyshev(a, (bb - a @ origin) / unit)
        local = (bb - a @ origin) / unit
        for direction in np.vstack([np.eye(k), -np.eye(k)]):
            extent = linprog(-direction, A_ub=a, b_ub=local, bounds=[(None, None)] * k,
                             method="highs")
            if extent.status == 3:
                raise InvalidInputError("A y <= b is unbounded; a Polygon must be bounded")
        if res.status != 0 or res.x is None:
            raise InvalidInputError(f"could not analyse A y <= b (linprog status {res.status})")
        # radii relative to the frame, whose data have max |b| = 1
        if res.x[-1] < -GEOMETRY_RTOL:
            raise InvalidInputError("A y <= b is empty (infeasible)")
        if res.x[-1] <= GEOMETRY_RTOL:
            raise InvalidInputError("A y <= b has no interior (degenerate polytope)")
        hs = HalfspaceIntersection(np.column_stack([a, -local]), res.x[:k])
        frame_verts = hs.intersections
        keep = np.ones(len(frame_verts), dtype=bool)
        for i in range(len(frame_verts)):
            if keep[i]:
                dup = np.linalg.norm(frame_verts[i + 1:] - frame_verts[i], axis=1) <= 1e-9
                keep[i + 1:] &= ~dup
        verts = origin + unit * frame_verts[keep]
        poly = cls.__new__(cls)
        if k == 2:
            mid = verts.mean(axis=0)
            order = np.argsort(np.arctan2(verts[:, 1] - mid[1], verts[:, 0] - mid[0]))
            verts = verts[order]
            poly._init(verts, *cls._edge_inequalities(verts))
        else:
            poly._init(verts, a, bb)
        return poly

    def __repr__(self) -> str:
        if self.dim == 2:
            return f"Polygon(vertices={self.vertices.tolist()})"
        return (f"Polygon.from_inequalities(A={self.normals.tolist()}, "
                f"b={self.offsets.tolist()})")

    @property
    def edges(self) -> np.ndarray:
        """2-D only: ``(m, 2, 2)`` array of edges ``(v_j, v_{j+1})``.

        Counter-clockwise, the last edge running from ``v_{m−1}`` back to ``v_0``.

        Raises
        ------
        ValueError
            For a polytope that is not 2-D (:meth:`from_inequalities` in another
            dimension).
        """
        if self.dim != 2:
            raise InvalidInputError("edges are defined for 2-D polygons only", argument='edges')
        return np.stack([self.vertices, np.roll(self.vertices, -1, axis=0)], axis=1)

    @property
    def capabilities(self) -> frozenset[str]:
        """``{"vertices", "inequalities"}``."""
        return frozenset({VERTICES, INEQUALITIES})

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` of ``{y : A y ≤ b}`` with unit-norm rows, shapes ``(m, k)`` and ``(m,)``.

        In 2-D one row per edge, ``n_jᵀ y ≤ n_jᵀ v_j`` (also for a polygon made by
        :meth:`from_inequalities`: redundant rows are gone); in other dimensions
        the rows given to :meth:`from_inequalities`, divided by their norms.
        """
        return self.normals, self.offsets

    @cached_property
    def _faces(self) -> list[tuple[list[int], np.ndarray]]:
        """Facet index sets of size ``1..k`` with the pseudo-inverses ``A_S⁺``."""
        rows = range(len(self.normals))
        return [(list(s), np.linalg.pinv(self.normals[list(s)]))
                for size in range(1, self.dim + 1) for s in combinations(rows, size)]

    def project(self, points: ArrayLike) -> np.ndarray:
        """Nearest point by enumerating faces.

        The projection lies in the relative interior of one face; that face's affine
        hull ``{A_S y = b_S}`` (``S`` a set of at most ``k`` facets) gives
        ``y = p − A_Sᵀ (A_S A_Sᵀ)⁺ (A_S p − b_S)``. The nearest *feasible* candidate
        over all ``S`` (and ``p`` itself when inside) is the projection.

        A candidate counts as feasible when ``A y ≤ b + τ`` with
        ``τ = PROJECT_RTOL (‖p‖_∞ + maxⱼ ‖vⱼ‖_∞)``, the size of the round-off in
        ``A y − b``: relative to the numbers involved, so the projection of
        ``a p`` onto ``a W`` is ``a P_W(p)`` at every scale ``a``.

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point ``p`` or ``N`` points, one per row.

        Returns
        -------
        numpy.ndarray, shape (k,) or (N, k)
            The nearest point of the polytope to each point, shaped like
            ``points``.

        Raises
        ------
        TypeError
            If ``points`` is not an array of numbers.
        ValueError
            If ``points`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        pts, single = _as_points(points, self.dim)
        a, b = self.normals, self.offsets
        tol = (PROJECT_RTOL * (np.max(np.abs(pts), axis=1)
                               + float(np.max(np.abs(self.vertices)))))[:, None]
        best = pts.copy()
        best_d = np.where(np.all(pts @ a.T <= b + tol, axis=1), 0.0, np.inf)
        for idx, pinv in self._faces:
            corr = pinv @ (a[idx] @ pts.T - b[idx][:, None])
            cand = pts - corr.T
            ok = np.all(cand @ a.T <= b + tol, axis=1)
            d = np.where(ok, np.linalg.norm(cand - pts, axis=1), np.inf)
            better = d < best_d
            best[better], best_d[better] = cand[better], d[better]
        return best[0] if single else best

    def min_dot(self, directions: ArrayLike) -> np.ndarray | float:
        """``min_j aᵀv_j`` over the vertices.

        Parameters
        ----------
        directions : array_like, shape (k,) or (N, k)
            One direction ``a`` or ``N`` directions, one per row.

        Returns
        -------
        float or numpy.ndarray, shape (N,)
            ``min_{y∈W} aᵀy`` per direction (finite: the polytope is bounded); a
            float for one direction.

        Raises
        ------
        TypeError
            If ``directions`` is not an array of numbers.
        ValueError
            If ``directions`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        a, single = _as_points(directions, self.dim, "directions")
        val = np.min(a @ self.vertices.T, axis=1)
        return float(val[0]) if single else val


@dataclass(frozen=True)
class PlanarView:
    """A bounded 2-D convex wall as the edge method and the dual see it.

    Attributes
    ----------
    vertices : ndarray, shape (V, 2)
        ``V = 1`` (a point), ``2`` (a segment) or ``≥ 3`` (a polygon, counter-clockwise).
    pairs : ndarray of int, shape (m, 2)
        Edge ``j`` runs from ``vertices[pairs[j, 0]]`` to ``vertices[pairs[j, 1]]``.
    normals : ndarray, shape (m, 2)
        Unit normals ``n_j = R(−90°)(v_end − v_start)/‖·‖`` (outward for a polygon).
    offsets : ndarray, shape (m,)
        ``n_jᵀ v_start``; a polygon is ``{y : n_jᵀ y ≤ offset_j ∀ j}``.
    closed : bool
        Whether the wall is a polygon with interior (``V ≥ 3``).
    """

    vertices: np.ndarray
    pairs: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    closed: bool


_VIEWS: WeakKeyDictionary[Wall, PlanarView | None] = WeakKeyDictionary()


def planar_view(wall: Wall) -> PlanarView | None:
    """The vertices and edges of a bounded 2-D convex wall, from its capabilities.

    From ``wall.vertices`` when the wall declares ``"vertices"``; otherwise, for a
    wall that declares ``"inequalities"`` only (no equalities), from the vertices of
    the bounded polygon ``{y : A y ≤ b}`` (:meth:`Polygon.from_inequalities`). The
    view is cached per wall object.

    Parameters
    ----------
    wall : Wall
        Any convex wall.

    Returns
    -------
    PlanarView or None
        ``None`` when the wall is not 2-D, or provides neither vertices nor an
        inequality description of a bounded polygon with interior.
    """
    if wall.dim != 2:
        return None
    try:
        return _VIEWS[wall]
    except (KeyError, TypeError):
        pass
    view = _planar_view(wall)
    try:
        _VIEWS[wall] = view
    except TypeError:  # a wall that cannot be weakly referenced is not cached
        pass
    return view


def _planar_view(wall: Wall) -> PlanarView | None:
    caps = wall.capabilities
    if VERTICES in caps:
        verts = np.array(cast(Any, wall).vertices, dtype=float).reshape(-1, 2)
    elif INEQUALITIES in caps and not len(wall.equalities[0]):
        try:
            verts = Polygon.from_inequalities(*wall.inequalities).vertices
        except ValueError:
            return None
    else:
        return None
    if len(verts) >= 3:
        area2 = float(np.sum(verts[:, 0] * np.roll(verts[:, 1], -1)
                             - verts[:, 1] * np.roll(verts[:, 0], -1)))
        if area2 < 0:
            verts = verts[::-1].copy()
        idx = np.arange(len(verts))
        pairs = np.column_stack([idx, np.roll(idx, -1)])
    elif len(verts) == 2:
        pairs = np.array([[0, 1]])
    else:
        pairs = np.zeros((0, 2), dtype=int)
    along = verts[pairs[:, 1]] - verts[pairs[:, 0]]
    pairs, along = pairs[np.any(along != 0.0, axis=1)], along[np.any(along != 0.0, axis=1)]
    normals = np.column_stack([along[:, 1], -along[:, 0]])
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = np.einsum("ij,ij->i", normals, verts[pairs[:, 0]])
    return PlanarView(verts, pairs, normals, offsets, len(verts) >= 3)
