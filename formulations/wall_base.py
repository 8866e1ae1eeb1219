"""The wall contract shared by every wall type: the :class:`Wall` base class and helpers."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike

from setnmpc.errors import InvalidInputError, InvalidTypeError
from setnmpc.validation import as_float_array, as_vector

GEOMETRY_RTOL = 1e-9

#: Capability: ``W = {y : nᵀy ≤ b}`` with attributes ``normal`` (unit ``n``) and ``offset``.
HALFSPACE = "halfspace"
#: Capability: ``W = {y : nᵀy = b}`` with attributes ``normal`` (unit ``n``) and ``offset``.
HYPERPLANE = "hyperplane"
#: Capability: ``W = conv(vertices)`` with an attribute ``vertices`` (rows; in 2-D in
#: order around the polygon, one or two rows for a point or a segment).
VERTICES = "vertices"
#: Capability: :attr:`Wall.inequalities` and :attr:`Wall.equalities` describe ``W``
#: exactly, ``W = {y : A y ≤ b, A_eq y = b_eq}``.
INEQUALITIES = "inequalities"
#: Every capability a wall can declare (what a distance backend may ask for).
CAPABILITIES = (HALFSPACE, HYPERPLANE, VERTICES, INEQUALITIES)

def _as_points(points: ArrayLike, dim: int, name: str = "points") -> tuple[np.ndarray, bool]:
    """Return ``(N, dim)`` finite points and whether a single ``(dim,)`` point was given."""
    pts = as_float_array(points, name)
    single = pts.ndim == 1
    pts = np.atleast_2d(pts)
    if pts.ndim != 2 or pts.shape[1] != dim:
        raise InvalidInputError(f"{name} must have shape ({dim},) or (N, {dim}), got "
                                f"{np.shape(points)}",
                                argument=name)
    if not np.all(np.isfinite(pts)):
        raise InvalidInputError(f"{name} contains NaN or inf", argument=name)
    return pts, single


def _unit_normal(normal: object, offset: object) -> tuple[np.ndarray, float]:
    n = as_vector(normal, "normal")
    if isinstance(offset, (bool, np.bool_)):
        raise InvalidTypeError(f"offset must be a number, got {offset!r}", argument="offset")
    try:
        b = float(offset)  # type: ignore[arg-type]
    except (TypeError, ValueError) as err:
        raise InvalidTypeError(f"offset must be a number, got {type(offset).__name__}",
                               argument='offset') from err
    if not np.isfinite(b):
        raise InvalidInputError("offset contains NaN or inf", argument='offset')
    if not np.all(np.isfinite(n)):
        raise InvalidInputError("normal contains NaN or inf", argument='normal')
    # scale by the largest entry first: ‖n‖ itself over- or underflows for entries
    # near 1e±200, which would turn a valid normal into a zero or infinite one
    scale = float(np.max(np.abs(n))) if n.size else 0.0
    if scale == 0.0:
        raise InvalidInputError("normal must be non-zero", argument='normal')
    scaled = n / scale
    norm = float(np.linalg.norm(scaled))
    return scaled / norm, (b / scale) / norm


class Wall(ABC):
    """Base class of convex walls; see the module docstring for the contract.

    Subclasses set ``dim``, implement :meth:`project` and :meth:`min_dot`, and
    describe what else they offer through :attr:`capabilities`: a subclass that
    overrides :attr:`inequalities` or :attr:`equalities` declares
    ``INEQUALITIES`` without further ado, which is all the SOCP needs (and, for
    a bounded 2-D wall, the edge method and the dual).
    """

    dim: int

    @property
    def capabilities(self) -> frozenset[str]:
        """What the wall provides to distance methods (names from ``CAPABILITIES``).

        Distance backends accept a wall by these, not by its class (as cvxpy's
        solvers accept a problem by its constraint types). The default is
        ``{"inequalities"}`` when the subclass overrides :attr:`inequalities` or
        :attr:`equalities`, otherwise nothing (only the approximations, which need
        :meth:`project` alone, apply).
        """
        cls = type(self)
        if cls.inequalities is not Wall.inequalities or cls.equalities is not Wall.equalities:
            return frozenset({INEQUALITIES})
        return frozenset()

    @property
    def members(self) -> tuple[Wall, ...]:
        """The convex pieces: ``(self,)`` for a convex wall."""
        return (self,)

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` of ``W = {y : A y ≤ b, A_eq y = b_eq}`` (rows of ``A`` unit norm).

        Exact when the wall declares ``INEQUALITIES``; the base class has none.
        """
        return np.zeros((0, self.dim)), np.zeros(0)

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A_eq, b_eq)`` of ``W = {y : A y ≤ b, A_eq y = b_eq}`` (see :attr:`inequalities`)."""
        return np.zeros((0, self.dim)), np.zeros(0)

    @abstractmethod
    def project(self, points: ArrayLike) -> np.ndarray:
        """Nearest point of ``W`` to each point (``(k,)`` or ``(N, k)``).

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point ``p`` or ``N`` points, one per row (``k`` = ``dim``).

        Returns
        -------
        numpy.ndarray, shape (k,) or (N, k)
            ``argmin_{y∈W} ‖p − y‖`` for each point, shaped like ``points``.
        """

    @abstractmethod
    def min_dot(self, directions: ArrayLike) -> np.ndarray | float:
        """``min_{y∈W} aᵀy`` for each direction ``a`` (``−∞`` if unbounded below).

        Parameters
        ----------
        directions : array_like, shape (k,) or (N, k)
            One direction ``a`` or ``N`` directions, one per row (``k`` = ``dim``).

        Returns
        -------
        float or numpy.ndarray, shape (N,)
            The minimum per direction: a float for one ``(k,)`` direction.
        """

    def distance_to(self, points: ArrayLike) -> np.ndarray | float:
        """Euclidean distance ``min_{y∈W} ‖p − y‖`` of each point.

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point ``p`` or ``N`` points, one per row (``k`` = ``dim``).

        Returns
        -------
        float or numpy.ndarray, shape (N,)
            ``‖p − project(p)‖`` per point (zero inside ``W``); a float for one
            ``(k,)`` point.

        Raises
        ------
        TypeError
            If ``points`` is not an array of numbers.
        ValueError
            If ``points`` is not of shape ``(k,)`` or ``(N, k)``, or holds NaN/inf.
        """
        pts, single = _as_points(points, self.dim)
        d = np.linalg.norm(pts - self.project(pts), axis=1)
        return float(d[0]) if single else d

    def contains(self, points: ArrayLike, tol: float = GEOMETRY_RTOL) -> np.ndarray | bool:
        """Whether each point lies in ``W`` up to ``tol`` (absolute distance).

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point ``p`` or ``N`` points, one per row (``k`` = ``dim``).
        tol : float
            Largest distance ``‖p − project(p)‖`` that still counts as inside,
            ``>= 0`` (default ``GEOMETRY_RTOL``).

        Returns
        -------
        bool or numpy.ndarray of bool, shape (N,)
            ``‖p − project(p)‖ ≤ tol`` per point; a bool for one ``(k,)`` point.

        Raises
        ------
        TypeError
            If ``points`` is not an array of numbers.
        ValueError
            If ``points`` is not of shape ``(k,)`` or ``(N, k)`` or holds NaN/inf,
            or ``tol`` is not a finite number ``>= 0``.
        """
        pts, single = _as_points(points, self.dim)
        if not (isinstance(tol, (int, float, np.floating, np.integer)) and np.isfinite(tol)
                and tol >= 0):
            raise InvalidInputError(f"tol must be a finite number >= 0, got {tol!r}",
                                    argument='tol')
        inside = np.linalg.norm(pts - self.project(pts), axis=1) <= tol
        return bool(inside[0]) if single else inside

