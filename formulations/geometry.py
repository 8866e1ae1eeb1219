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

import numpy as np
from numpy.typing import ArrayLike

from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError
from setnmpc.validation import as_vector

from .polygon import Polygon
from .wall_base import (
    CAPABILITIES,
    GEOMETRY_RTOL,
    HALFSPACE,
    HYPERPLANE,
    INEQUALITIES,
    VERTICES,
    Wall,
    _as_points,
    _unit_normal,
)

__all__ = ["CAPABILITIES", "GEOMETRY_RTOL", "HALFSPACE", "HYPERPLANE", "INEQUALITIES",
           "VERTICES", "HalfPlane", "Line", "Polygon", "Segment", "Wall", "Walls"]


class _Hyperplane(Wall):
    """What a half-plane and a line share: the unit normal ``n`` and offset ``b``."""

    def __init__(self, normal: object, offset: object) -> None:
        self.normal, self.offset = _unit_normal(normal, offset)
        self.dim = self.normal.size

    def __repr__(self) -> str:
        return f"{type(self).__name__}(normal={self.normal.tolist()}, offset={self.offset!r})"

    def _along_normal(self, directions: ArrayLike) -> tuple[np.ndarray, np.ndarray, bool]:
        """``μ = aᵀn`` per direction, whether ``a = μ n`` (up to tolerance), single flag."""
        a, single = _as_points(directions, self.dim, "directions")
        mu = a @ self.normal
        parallel = np.linalg.norm(a - mu[:, None] * self.normal, axis=1) <= GEOMETRY_RTOL * (
            1.0 + np.linalg.norm(a, axis=1))
        return mu, parallel, single


class HalfPlane(_Hyperplane):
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

    @property
    def capabilities(self) -> frozenset[str]:
        """``{"halfspace", "inequalities"}``."""
        return frozenset({HALFSPACE, INEQUALITIES})

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b) = (nᵀ, [b])``: the one row ``nᵀy ≤ b``, shapes ``(1, k)`` and ``(1,)``."""
        return self.normal[None, :], np.array([self.offset])

    def project(self, points: ArrayLike) -> np.ndarray:
        """``p − max(0, nᵀp − b) n``.

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point ``p`` or ``N`` points, one per row.

        Returns
        -------
        numpy.ndarray, shape (k,) or (N, k)
            The nearest point of the half-plane to each point (the point itself
            when it lies inside), shaped like ``points``.

        Raises
        ------
        TypeError
            If ``points`` is not an array of numbers.
        ValueError
            If ``points`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        pts, single = _as_points(points, self.dim)
        out = pts - np.maximum(pts @ self.normal - self.offset, 0.0)[:, None] * self.normal
        return out[0] if single else out

    def min_dot(self, directions: ArrayLike) -> np.ndarray | float:
        """``μ b`` when ``a = μ n`` with ``μ ≤ 0`` (a points into the wall), else ``−∞``.

        Parameters
        ----------
        directions : array_like, shape (k,) or (N, k)
            One direction ``a`` or ``N`` directions, one per row; ``a`` counts as
            ``μ n`` when ``‖a − (aᵀn) n‖ ≤ GEOMETRY_RTOL (1 + ‖a‖)``.

        Returns
        -------
        float or numpy.ndarray, shape (N,)
            ``min_{y∈W} aᵀy`` per direction: a float for one direction, ``−∞``
            where ``aᵀy`` is unbounded below on the half-plane.

        Raises
        ------
        TypeError
            If ``directions`` is not an array of numbers.
        ValueError
            If ``directions`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        mu, parallel, single = self._along_normal(directions)
        val = np.where(parallel & (mu <= 0), mu * self.offset, -np.inf)
        return float(val[0]) if single else val


class Line(_Hyperplane):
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

    @property
    def capabilities(self) -> frozenset[str]:
        """``{"hyperplane", "inequalities"}``."""
        return frozenset({HYPERPLANE, INEQUALITIES})

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A_eq, b_eq) = (nᵀ, [b])``: the one row ``nᵀy = b``, shapes ``(1, k)`` and ``(1,)``."""
        return self.normal[None, :], np.array([self.offset])

    def project(self, points: ArrayLike) -> np.ndarray:
        """``p − (nᵀp − b) n``.

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point ``p`` or ``N`` points, one per row.

        Returns
        -------
        numpy.ndarray, shape (k,) or (N, k)
            The orthogonal projection of each point onto the hyperplane, shaped
            like ``points``.

        Raises
        ------
        TypeError
            If ``points`` is not an array of numbers.
        ValueError
            If ``points`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        pts, single = _as_points(points, self.dim)
        out = pts - (pts @ self.normal - self.offset)[:, None] * self.normal
        return out[0] if single else out

    def min_dot(self, directions: ArrayLike) -> np.ndarray | float:
        """``μ b`` when ``a = μ n``, else ``−∞``.

        Parameters
        ----------
        directions : array_like, shape (k,) or (N, k)
            One direction ``a`` or ``N`` directions, one per row; ``a`` counts as
            ``μ n`` when ``‖a − (aᵀn) n‖ ≤ GEOMETRY_RTOL (1 + ‖a‖)``.

        Returns
        -------
        float or numpy.ndarray, shape (N,)
            ``min_{y∈W} aᵀy`` per direction: a float for one direction, ``−∞``
            for a direction not normal to the hyperplane.

        Raises
        ------
        TypeError
            If ``directions`` is not an array of numbers.
        ValueError
            If ``directions`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        mu, parallel, single = self._along_normal(directions)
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
        If the end points are empty (a 0-D segment), differ in length or hold NaN/inf.
    """

    def __init__(self, start: object, end: object) -> None:
        self.start = as_vector(start, "start")
        if self.start.size == 0:
            raise DimensionError("start must have at least one coordinate (an empty segment "
                                 "is no wall)", argument="start")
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
    def capabilities(self) -> frozenset[str]:
        """``{"vertices", "inequalities"}``."""
        return frozenset({VERTICES, INEQUALITIES})

    @property
    def vertices(self) -> np.ndarray:
        """The end points as rows (one row for a zero-length segment)."""
        if self.length == 0.0:
            return self.start[None, :]
        return np.vstack([self.start, self.end])

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` bounding the segment along its direction: ``uᵀs ≤ uᵀy ≤ uᵀe``.

        With ``u = (e − s)/‖e − s‖`` the rows are ``u`` and ``−u`` (shapes ``(2, k)``
        and ``(2,)``); together with :attr:`equalities`, which pin ``y`` to the line
        through ``s`` and ``e``, they describe the segment exactly. A zero-length
        segment has none (shapes ``(0, k)`` and ``(0,)``): its equalities pin ``y = s``.
        """
        if self.length == 0.0:
            return np.zeros((0, self.dim)), np.zeros(0)
        u = self.direction / self.length
        return np.vstack([u, -u]), np.array([u @ self.end, -(u @ self.start)])

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A_eq, b_eq)`` of the line through ``s`` and ``e``: ``A_eq y = A_eq s``.

        The ``k − 1`` rows of ``A_eq`` are an orthonormal basis of the orthogonal
        complement of ``e − s`` (shapes ``(k − 1, k)`` and ``(k − 1,)``); a zero-length
        segment gives ``(I, s)``, the point ``y = s``.
        """
        if self.length == 0.0:
            return np.eye(self.dim), self.start.copy()
        # Rows spanning the orthogonal complement of the direction.
        _, _, vt = np.linalg.svd(self.direction[None, :])
        comp = vt[1:]
        return comp, comp @ self.start

    def project(self, points: ArrayLike) -> np.ndarray:
        """``s + clip(λ, 0, 1) (e − s)`` with ``λ = (p − s)ᵀ(e − s)/‖e − s‖²``.

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point ``p`` or ``N`` points, one per row.

        Returns
        -------
        numpy.ndarray, shape (k,) or (N, k)
            The nearest point of the segment to each point (``s`` for every point
            when the segment has zero length), shaped like ``points``.

        Raises
        ------
        TypeError
            If ``points`` is not an array of numbers.
        ValueError
            If ``points`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        pts, single = _as_points(points, self.dim)
        dd = float(self.direction @ self.direction)
        lam = np.zeros(len(pts)) if dd == 0.0 else np.clip(
            (pts - self.start) @ self.direction / dd, 0.0, 1.0)
        out = self.start + lam[:, None] * self.direction
        return out[0] if single else out

    def min_dot(self, directions: ArrayLike) -> np.ndarray | float:
        """``min(aᵀs, aᵀe)``.

        Parameters
        ----------
        directions : array_like, shape (k,) or (N, k)
            One direction ``a`` or ``N`` directions, one per row.

        Returns
        -------
        float or numpy.ndarray, shape (N,)
            ``min_{y∈W} aᵀy`` per direction (always finite: a segment is bounded);
            a float for one direction.

        Raises
        ------
        TypeError
            If ``directions`` is not an array of numbers.
        ValueError
            If ``directions`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        a, single = _as_points(directions, self.dim, "directions")
        val = np.minimum(a @ self.start, a @ self.end)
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
            raise InvalidTypeError("walls must be a sequence of Wall objects",
                                   argument='walls') from err
        flat: list[Wall] = []
        for w in items:
            if not isinstance(w, Wall):
                raise InvalidTypeError(f"walls must hold Wall objects, got {type(w).__name__}",
                                       argument='walls')
            flat.extend(w.members)
        if not flat:
            raise InvalidInputError("walls must hold at least one wall", argument='walls')
        dims = {w.dim for w in flat}
        if len(dims) != 1:
            raise InvalidInputError(f"walls must share one dimension, got {sorted(dims)}",
                                    argument='walls')
        self._members = tuple(flat)
        self.dim = flat[0].dim

    def __repr__(self) -> str:
        return f"Walls({list(self._members)!r})"

    @property
    def members(self) -> tuple[Wall, ...]:
        """The convex member walls, nested unions flattened, in the order given."""
        return self._members

    @property
    def capabilities(self) -> frozenset[str]:
        """None: a union is not convex; distance methods take its members one by one."""
        return frozenset()

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        """Not available: a union is not convex and has no H-representation.

        Ask each of :attr:`members` instead.

        Raises
        ------
        TypeError
            Always.
        """
        raise InvalidTypeError("a union of walls is not convex and has no H-representation")

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        """Not available: a union is not convex and has no H-representation.

        Ask each of :attr:`members` instead.

        Raises
        ------
        TypeError
            Always.
        """
        raise InvalidTypeError("a union of walls is not convex and has no H-representation")

    def project(self, points: ArrayLike) -> np.ndarray:
        """Nearest point over all members.

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point or ``N`` points, one per row.

        Returns
        -------
        numpy.ndarray, shape (k,) or (N, k)
            For each point, the nearest of the members' projections (the first
            such member on a tie), shaped like ``points``.

        Raises
        ------
        TypeError
            If ``points`` is not an array of numbers.
        ValueError
            If ``points`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        pts, single = _as_points(points, self.dim)
        cands = np.stack([w.project(pts) for w in self._members])  # (M, N, k)
        idx = np.argmin(np.linalg.norm(cands - pts, axis=2), axis=0)
        out = cands[idx, np.arange(len(pts))]
        return out[0] if single else out

    def min_dot(self, directions: ArrayLike) -> np.ndarray | float:
        """``min`` over members.

        Parameters
        ----------
        directions : array_like, shape (k,) or (N, k)
            One direction ``a`` or ``N`` directions, one per row.

        Returns
        -------
        float or numpy.ndarray, shape (N,)
            ``min_{y∈W} aᵀy = min_i min_{y∈Wᵢ} aᵀy`` over the members ``Wᵢ`` per
            direction (``−∞`` if any member is unbounded below along it); a float
            for one direction.

        Raises
        ------
        TypeError
            If ``directions`` is not an array of numbers.
        ValueError
            If ``directions`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        vals = np.min(np.stack([np.atleast_1d(w.min_dot(directions)) for w in self._members]),
                      axis=0)
        return float(vals[0]) if np.ndim(directions) == 1 else vals
