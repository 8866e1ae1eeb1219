"""Walls: the convex sets an ellipsoid of positions keeps its distance from.

Every wall is a closed convex set ``W ⊂ ℝᵏ`` described two ways, so that every
distance method finds what it needs:

* an H-representation ``A y ≤ b``, ``A_eq y = b_eq`` (:attr:`Wall.inequalities`,
  :attr:`Wall.equalities`), used by the SOCP;
* geometric data: unit normals and offsets, vertices, the nearest point
  :meth:`Wall.project` and the minimum of a linear function
  :meth:`Wall.min_dot` ``= min_{y∈W} aᵀy`` (``−∞`` when unbounded below), used by
  the closed forms and the separating-direction dual.

A :class:`Walls` union is not convex; distance methods take the minimum over its
members.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from functools import cached_property
from itertools import combinations

import numpy as np

from setnmpc._validation import as_float_array, as_matrix, as_vector

#: Relative tolerance for membership, convexity and feasibility tests.
GEOMETRY_RTOL = 1e-9

__all__ = ["HalfPlane", "Line", "Polygon", "Segment", "Wall", "Walls"]


def _as_points(points: object, dim: int, name: str = "points") -> tuple[np.ndarray, bool]:
    """Return ``(N, dim)`` finite points and whether a single ``(dim,)`` point was given."""
    pts = as_float_array(points, name)
    single = pts.ndim == 1
    pts = np.atleast_2d(pts)
    if pts.ndim != 2 or pts.shape[1] != dim:
        raise ValueError(f"{name} must have shape ({dim},) or (N, {dim}), got {np.shape(points)}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{name} contains NaN or inf")
    return pts, single


def _unit_normal(normal: object, offset: object) -> tuple[np.ndarray, float]:
    n = as_vector(normal, "normal")
    try:
        b = float(offset)  # type: ignore[arg-type]
    except (TypeError, ValueError) as err:
        raise TypeError(f"offset must be a number, got {type(offset).__name__}") from err
    if not np.isfinite(b):
        raise ValueError("offset contains NaN or inf")
    norm = float(np.linalg.norm(n))
    if norm == 0.0:
        raise ValueError("normal must be non-zero")
    return n / norm, b / norm


class Wall(ABC):
    """Base class of convex walls; see the module docstring for the contract.

    Subclasses set :attr:`dim`, :attr:`inequalities`, :attr:`equalities` and
    implement :meth:`project` and :meth:`min_dot`.
    """

    dim: int

    @property
    def members(self) -> tuple[Wall, ...]:
        """The convex pieces: ``(self,)`` for a convex wall."""
        return (self,)

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` with ``W ⊆ {y : A y ≤ b}`` (rows of ``A`` have unit norm)."""
        return np.zeros((0, self.dim)), np.zeros(0)

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A_eq, b_eq)`` with ``W ⊆ {y : A_eq y = b_eq}``."""
        return np.zeros((0, self.dim)), np.zeros(0)

    @abstractmethod
    def project(self, points: object) -> np.ndarray:
        """Nearest point of ``W`` to each point (``(k,)`` or ``(N, k)``)."""

    @abstractmethod
    def min_dot(self, directions: object) -> np.ndarray | float:
        """``min_{y∈W} aᵀy`` for each direction ``a`` (``−∞`` if unbounded below)."""

    def distance_to(self, points: object) -> np.ndarray | float:
        """Euclidean distance ``min_{y∈W} ‖p − y‖`` of each point."""
        pts, single = _as_points(points, self.dim)
        d = np.linalg.norm(pts - self.project(pts), axis=1)
        return float(d[0]) if single else d

    def contains(self, points: object, tol: float = GEOMETRY_RTOL) -> np.ndarray | bool:
        """Whether each point lies in ``W`` up to ``tol`` (absolute distance)."""
        pts, single = _as_points(points, self.dim)
        inside = np.linalg.norm(pts - self.project(pts), axis=1) <= tol
        return bool(inside[0]) if single else inside


class HalfPlane(Wall):
    r"""The solid side ``{y : nᵀy ≤ b}`` of a hyperplane (a half-space in ``k``-D).

    Parameters
    ----------
    normal : array_like, shape (k,)
        Outward normal ``n`` (pointing away from the wall); normalised internally.
    offset : float
        Offset ``b``; both are divided by ``‖n‖``.

    Raises
    ------
    ValueError
        If ``normal`` is zero or either argument holds NaN/inf.
    """

    def __init__(self, normal: object, offset: object) -> None:
        self.normal, self.offset = _unit_normal(normal, offset)
        self.dim = self.normal.size

    def __repr__(self) -> str:
        return f"HalfPlane(normal={self.normal.tolist()}, offset={self.offset!r})"

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        return self.normal[None, :], np.array([self.offset])

    def project(self, points: object) -> np.ndarray:
        """``p − max(0, nᵀp − b) n``."""
        pts, single = _as_points(points, self.dim)
        out = pts - np.maximum(pts @ self.normal - self.offset, 0.0)[:, None] * self.normal
        return out[0] if single else out

    def min_dot(self, directions: object) -> np.ndarray | float:
        """``−μ b`` when ``a = −μ n`` with ``μ ≥ 0``, else ``−∞``."""
        a, single = _as_points(directions, self.dim, "directions")
        mu = -(a @ self.normal)
        parallel = np.linalg.norm(a + mu[:, None] * self.normal, axis=1) <= GEOMETRY_RTOL * (
            1.0 + np.linalg.norm(a, axis=1))
        val = np.where(parallel & (mu >= 0), -mu * self.offset, -np.inf)
        return float(val[0]) if single else val


class Line(Wall):
    """The hyperplane ``{y : nᵀy = b}`` (an infinite line in 2-D).

    Parameters
    ----------
    normal : array_like, shape (k,)
        Normal ``n``; normalised internally.
    offset : float
        Offset ``b``.

    Raises
    ------
    ValueError
        If ``normal`` is zero or either argument holds NaN/inf.
    """

    def __init__(self, normal: object, offset: object) -> None:
        self.normal, self.offset = _unit_normal(normal, offset)
        self.dim = self.normal.size

    def __repr__(self) -> str:
        return f"Line(normal={self.normal.tolist()}, offset={self.offset!r})"

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        return self.normal[None, :], np.array([self.offset])

    def project(self, points: object) -> np.ndarray:
        """``p − (nᵀp − b) n``."""
        pts, single = _as_points(points, self.dim)
        out = pts - (pts @ self.normal - self.offset)[:, None] * self.normal
        return out[0] if single else out

    def min_dot(self, directions: object) -> np.ndarray | float:
        """``μ b`` when ``a = μ n``, else ``−∞``."""
        a, single = _as_points(directions, self.dim, "directions")
        mu = a @ self.normal
        parallel = np.linalg.norm(a - mu[:, None] * self.normal, axis=1) <= GEOMETRY_RTOL * (
            1.0 + np.linalg.norm(a, axis=1))
        val = np.where(parallel, mu * self.offset, -np.inf)
        return float(val[0]) if single else val


class Segment(Wall):
    """The segment ``{s + λ (e − s) : 0 ≤ λ ≤ 1}``; a zero-length one is a point.

    Parameters
    ----------
    start, end : array_like, shape (k,)
        End points ``s`` and ``e``.

    Raises
    ------
    ValueError
        If the end points differ in length or hold NaN/inf.
    """

    def __init__(self, start: object, end: object) -> None:
        self.start = as_vector(start, "start")
        self.end = as_vector(end, "end", dim=self.start.size)
        self.dim = self.start.size
        self.direction = self.end - self.start

    def __repr__(self) -> str:
        return f"Segment(start={self.start.tolist()}, end={self.end.tolist()})"

    @property
    def length(self) -> float:
        """``‖e − s‖``."""
        return float(np.linalg.norm(self.direction))

    @property
    def vertices(self) -> np.ndarray:
        """The end points as rows (one row for a zero-length segment)."""
        if self.length == 0.0:
            return self.start[None, :]
        return np.vstack([self.start, self.end])

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        if self.length == 0.0:
            return np.zeros((0, self.dim)), np.zeros(0)
        u = self.direction / self.length
        return np.vstack([u, -u]), np.array([u @ self.end, -(u @ self.start)])

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        if self.length == 0.0:
            return np.eye(self.dim), self.start.copy()
        # Rows spanning the orthogonal complement of the direction.
        _, _, vt = np.linalg.svd(self.direction[None, :])
        comp = vt[1:]
        return comp, comp @ self.start

    def project(self, points: object) -> np.ndarray:
        """``s + clip(λ, 0, 1) (e − s)`` with ``λ = (p − s)ᵀ(e − s)/‖e − s‖²``."""
        pts, single = _as_points(points, self.dim)
        dd = float(self.direction @ self.direction)
        lam = np.zeros(len(pts)) if dd == 0.0 else np.clip(
            (pts - self.start) @ self.direction / dd, 0.0, 1.0)
        out = self.start + lam[:, None] * self.direction
        return out[0] if single else out

    def min_dot(self, directions: object) -> np.ndarray | float:
        """``min(aᵀs, aᵀe)``."""
        a, single = _as_points(directions, self.dim, "directions")
        val = np.minimum(a @ self.start, a @ self.end)
        return float(val[0]) if single else val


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
            raise ValueError(f"vertices must have shape (m, 2); use Polygon.from_inequalities "
                             f"for other dimensions, got shape {v.shape}")
        if v.shape[0] < 3:
            raise ValueError(f"vertices must hold at least 3 points, got {v.shape[0]}")
        edges = np.roll(v, -1, axis=0) - v
        lengths = np.linalg.norm(edges, axis=1)
        scale = float(np.max(np.abs(v - v.mean(axis=0)))) or 1.0
        if np.any(lengths <= GEOMETRY_RTOL * scale):
            raise ValueError("vertices must be distinct (found a zero-length edge)")
        cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(
            edges, -1, axis=0)[:, 0]
        area2 = float(np.sum(v[:, 0] * np.roll(v, -1, axis=0)[:, 1]
                             - v[:, 1] * np.roll(v, -1, axis=0)[:, 0]))
        if abs(area2) <= GEOMETRY_RTOL * scale**2:
            raise ValueError("vertices are collinear: the polygon has zero area")
        sign = np.sign(area2)
        tol = GEOMETRY_RTOL * scale**2
        turns = np.arctan2(sign * cross, np.einsum("ij,ij->i", edges, np.roll(edges, -1, axis=0)))
        if np.any(sign * cross < -tol) or abs(float(np.sum(turns)) - 2 * np.pi) > 1e-6:
            raise ValueError("vertices must form a convex polygon (listed in order, "
                             "no reflex angle, no self-intersection)")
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
            unbounded or has no interior, or the data hold NaN/inf.
        """
        from scipy.optimize import linprog
        from scipy.spatial import HalfspaceIntersection

        a = as_matrix(A, "A")
        bb = as_vector(b, "b", dim=a.shape[0])
        norms = np.linalg.norm(a, axis=1)
        if np.any(norms == 0.0):
            raise ValueError("A must have no zero rows")
        a, bb = a / norms[:, None], bb / norms
        k = a.shape[1]
        # Chebyshev centre: max r s.t. a_iᵀx + r ≤ b_i; gives an interior point.
        res = linprog(np.r_[np.zeros(k), -1.0], A_ub=np.column_stack([a, np.ones(len(a))]),
                      b_ub=bb, bounds=[(None, None)] * k + [(None, None)], method="highs")
        for direction in np.vstack([np.eye(k), -np.eye(k)]):
            extent = linprog(-direction, A_ub=a, b_ub=bb, bounds=[(None, None)] * k,
                             method="highs")
            if extent.status == 3:
                raise ValueError("A y <= b is unbounded; a Polygon must be bounded")
        if res.status != 0:
            raise ValueError(f"could not analyse A y <= b (linprog status {res.status})")
        scale = max(1.0, float(np.max(np.abs(bb))))
        if res.x[-1] < -GEOMETRY_RTOL * scale:
            raise ValueError("A y <= b is empty (infeasible)")
        if res.x[-1] <= GEOMETRY_RTOL * scale:
            raise ValueError("A y <= b has no interior (degenerate polytope)")
        hs = HalfspaceIntersection(np.column_stack([a, -bb]), res.x[:k])
        verts = hs.intersections
        keep = np.ones(len(verts), dtype=bool)
        for i in range(len(verts)):
            if keep[i]:
                dup = np.linalg.norm(verts[i + 1:] - verts[i], axis=1) <= 1e-9 * scale
                keep[i + 1:] &= ~dup
        verts = verts[keep]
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
        """2-D only: ``(m, 2, 2)`` array of edges ``(v_j, v_{j+1})``."""
        if self.dim != 2:
            raise ValueError("edges are defined for 2-D polygons only")
        return np.stack([self.vertices, np.roll(self.vertices, -1, axis=0)], axis=1)

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        return self.normals, self.offsets

    @cached_property
    def _faces(self) -> list[tuple[list[int], np.ndarray]]:
        """Facet index sets of size ``1..k`` with the pseudo-inverses ``A_S⁺``."""
        rows = range(len(self.normals))
        return [(list(s), np.linalg.pinv(self.normals[list(s)]))
                for size in range(1, self.dim + 1) for s in combinations(rows, size)]

    def project(self, points: object) -> np.ndarray:
        """Nearest point by enumerating faces.

        The projection lies in the relative interior of one face; that face's affine
        hull ``{A_S y = b_S}`` (``S`` a set of at most ``k`` facets) gives
        ``y = p − A_Sᵀ (A_S A_Sᵀ)⁺ (A_S p − b_S)``. The nearest *feasible* candidate
        over all ``S`` (and ``p`` itself when inside) is the projection.
        """
        pts, single = _as_points(points, self.dim)
        a, b = self.normals, self.offsets
        scale = max(1.0, float(np.max(np.abs(self.vertices))))
        tol = 1e-9 * scale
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

    def min_dot(self, directions: object) -> np.ndarray | float:
        """``min_j aᵀv_j`` over the vertices."""
        a, single = _as_points(directions, self.dim, "directions")
        val = np.min(a @ self.vertices.T, axis=1)
        return float(val[0]) if single else val


class Walls(Wall):
    """A union of walls; the distance to it is the minimum over the members.

    Parameters
    ----------
    walls : sequence of Wall
        At least one wall, all of the same dimension (nested unions are flattened).

    Raises
    ------
    TypeError
        If a member is not a :class:`Wall`.
    ValueError
        If the sequence is empty or the dimensions differ.
    """

    def __init__(self, walls: object) -> None:
        try:
            items = list(walls)  # type: ignore[call-overload]
        except TypeError as err:
            raise TypeError("walls must be a sequence of Wall objects") from err
        flat: list[Wall] = []
        for w in items:
            if not isinstance(w, Wall):
                raise TypeError(f"walls must hold Wall objects, got {type(w).__name__}")
            flat.extend(w.members)
        if not flat:
            raise ValueError("walls must hold at least one wall")
        dims = {w.dim for w in flat}
        if len(dims) != 1:
            raise ValueError(f"walls must share one dimension, got {sorted(dims)}")
        self._members = tuple(flat)
        self.dim = flat[0].dim

    def __repr__(self) -> str:
        return f"Walls({list(self._members)!r})"

    @property
    def members(self) -> tuple[Wall, ...]:
        return self._members

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        raise TypeError("a union of walls is not convex and has no H-representation")

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        raise TypeError("a union of walls is not convex and has no H-representation")

    def project(self, points: object) -> np.ndarray:
        """Nearest point over all members."""
        pts, single = _as_points(points, self.dim)
        cands = np.stack([w.project(pts) for w in self._members])  # (M, N, k)
        idx = np.argmin(np.linalg.norm(cands - pts, axis=2), axis=0)
        out = cands[idx, np.arange(len(pts))]
        return out[0] if single else out

    def min_dot(self, directions: object) -> np.ndarray | float:
        """``min`` over members."""
        vals = np.min(np.stack([np.atleast_1d(w.min_dot(directions)) for w in self._members]),
                      axis=0)
        return float(vals[0]) if np.ndim(directions) == 1 else vals
