"""Moving walls: a convex wall translated by a constant velocity per step.

A :class:`MovingWall` ``W(t) = W₀ + t·v`` is the wall ``W₀`` translated by ``t``
times the velocity ``v`` at the plant's step ``t`` (the closed-loop time, not the
planner's tree depth: the planner's step ``i`` from the problem's start time ``t₀``
is measured at ``t₀ + i``, :attr:`formulations.PlanningProblem.time`). As a
:class:`~formulations.Wall` it is ``W₀`` (the wall at time 0), so a distance
method that knows nothing of time measures the wall at time 0; the rewards
resolve it with :func:`wall_at` before they ask for a distance.

A union may mix fixed and moving walls: ``Walls([HalfPlane(...), MovingWall(...)])``
keeps each member as given, and :func:`wall_at` resolves only the moving ones.

Because ``d(E(c, X), W₀ + o) = d(E(c − o, X), W₀)``, the symbolic forms
(:mod:`formulations.symbolic_rewards`) measure a moving member by shifting the
ellipsoid's centre by ``−t·v`` with ``t`` a symbol, so one compiled kernel serves
every time.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any
from weakref import WeakKeyDictionary

import numpy as np
from numpy.typing import ArrayLike

from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError
from setnmpc.validation import as_float_array

from .geometry import HalfPlane, Line, Polygon, Segment, Walls
from .wall_base import INEQUALITIES, Wall

__all__ = ["MovingWall", "is_moving", "translated", "wall_at"]

#: Translated walls a :class:`MovingWall` keeps (one per time asked; oldest dropped),
#: so the distance backends' per-wall caches see the same object at the same time.
AT_CACHE_SIZE = 64


#: The fixed unions of a union with moving members, per time (see :func:`wall_at`).
_UNIONS_AT: WeakKeyDictionary[Wall, OrderedDict[float, Wall]] = WeakKeyDictionary()


class _TranslatedWall(Wall):
    """``W + o`` for a wall type :func:`translated` has no closed form for.

    It offers the H-representation (``A y ≤ b + A o``) when ``W`` does, the
    nearest point ``project(p − o) + o`` and ``min_dot(a) + aᵀo``.
    """

    def __init__(self, wall: Wall, offset: np.ndarray) -> None:
        self.wall, self.offset, self.dim = wall, offset, wall.dim

    def __repr__(self) -> str:
        return f"translated({self.wall!r}, {self.offset.tolist()})"

    @property
    def capabilities(self) -> frozenset[str]:
        """``{"inequalities"}`` when the translated wall has them, else none."""
        return frozenset({INEQUALITIES}) & self.wall.capabilities

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b + A o)``."""
        a, b = self.wall.inequalities
        return a, b + a @ self.offset

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A_eq, b_eq + A_eq o)``."""
        a, b = self.wall.equalities
        return a, b + a @ self.offset

    def project(self, points: ArrayLike) -> np.ndarray:
        """``project_W(p − o) + o``.

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point or ``N`` points.

        Returns
        -------
        numpy.ndarray
            The nearest points, shaped like ``points``.
        """
        pts = np.asarray(points, dtype=float)
        return self.wall.project(pts - self.offset) + self.offset

    def min_dot(self, directions: ArrayLike) -> np.ndarray | float:
        """``min_{y∈W} aᵀy + aᵀo``.

        Parameters
        ----------
        directions : array_like, shape (k,) or (N, k)
            One direction or ``N`` directions.

        Returns
        -------
        float or numpy.ndarray
            The minimum per direction.
        """
        a = np.asarray(directions, dtype=float)
        return self.wall.min_dot(a) + a @ self.offset


def translated(wall: Wall, offset: ArrayLike) -> Wall:
    """The wall ``W + o = {y + o : y ∈ W}``, of the same kind where the kind is known.

    Half-planes and lines keep their normal with offset ``b + nᵀo``; segments and
    polygons move their vertices (polygons keep their normals, offsets ``b + Ao``);
    a union moves every member; any other wall is wrapped (its inequalities, nearest
    point and ``min_dot`` translated). A zero offset returns ``wall`` itself.

    Parameters
    ----------
    wall : Wall
        ``W``.
    offset : array_like, shape (k,)
        ``o``, finite, of the wall's dimension.

    Returns
    -------
    Wall
        ``W + o``.

    Raises
    ------
    InvalidTypeError
        If ``wall`` is not a :class:`~formulations.Wall`.
    DimensionError
        If ``offset`` is not a vector of the wall's dimension.
    InvalidInputError
        If ``offset`` holds NaN or inf.
    """
    if not isinstance(wall, Wall):
        raise InvalidTypeError(f"wall must be a formulations Wall, got {type(wall).__name__}",
                               argument="wall")
    o = as_float_array(offset, "offset")
    if o.shape != (wall.dim,):
        raise DimensionError(f"offset must have shape ({wall.dim},), got {o.shape}",
                             argument="offset")
    if not np.all(np.isfinite(o)):
        raise InvalidInputError("offset contains NaN or inf", argument="offset")
    return _translated(wall, o)


def _translated(wall: Wall, o: np.ndarray) -> Wall:
    if not np.any(o):
        return wall
    if isinstance(wall, MovingWall):
        return MovingWall(_translated(wall.wall, o), wall.velocity)
    if isinstance(wall, Walls):
        return Walls([_translated(m, o) for m in wall.members])
    if type(wall) in (HalfPlane, Line):
        plane: Any = wall
        kind: Any = type(wall)
        return kind(plane.normal, float(plane.offset + plane.normal @ o))
    if type(wall) is Segment:
        seg: Any = wall
        return Segment(seg.start + o, seg.end + o)
    if type(wall) is Polygon:
        poly: Any = wall
        out = Polygon.__new__(Polygon)
        out._init(poly.vertices + o, poly.normals.copy(), poly.offsets + poly.normals @ o)
        return out
    return _TranslatedWall(wall, o)


class MovingWall(Wall):
    """The wall ``W(t) = W₀ + t·v``: ``wall`` translated by ``velocity`` per step.

    As a :class:`~formulations.Wall` it is ``W₀`` (its position at time 0: every
    property and method of ``wall`` is offered unchanged), so it can stand in a
    :class:`~formulations.Walls` union beside fixed walls. :meth:`at` gives the fixed
    wall at a time; the rewards measure the ``i``-th predicted set against
    ``at(problem.time + i)``.

    Parameters
    ----------
    wall : Wall
        ``W₀``, convex or a union (each member then moves with the same velocity).
    velocity : array_like, shape (k,)
        ``v``, the translation per step, finite, of the wall's dimension.

    Raises
    ------
    InvalidTypeError
        If ``wall`` is not a :class:`~formulations.Wall` (``argument="wall"``).
    DimensionError
        If ``velocity`` is not a vector of the wall's dimension (``argument="velocity"``).
    InvalidInputError
        If ``velocity`` holds NaN or inf (``argument="velocity"``).
    """

    wall: Wall
    velocity: np.ndarray

    def __init__(self, wall: Wall, velocity: ArrayLike) -> None:
        if not isinstance(wall, Wall):
            raise InvalidTypeError(f"wall must be a formulations Wall, got "
                                   f"{type(wall).__name__}", argument="wall")
        if isinstance(wall, MovingWall):  # velocities add
            velocity = np.asarray(velocity, dtype=float) + wall.velocity
            wall = wall.wall
        v = as_float_array(velocity, "velocity")
        if v.shape != (wall.dim,):
            raise DimensionError(f"velocity must have shape ({wall.dim},) for a {wall.dim}-D "
                                 f"wall, got {np.shape(velocity)}", argument="velocity")
        if not np.all(np.isfinite(v)):
            raise InvalidInputError(f"velocity must be finite, got {v.tolist()}",
                                    argument="velocity")
        self.wall, self.velocity, self.dim = wall, v, wall.dim
        self._at: OrderedDict[float, Wall] = OrderedDict()
        parts = wall.members
        self._members: tuple[Wall, ...] = (self,) if len(parts) == 1 and parts[0] is wall \
            else tuple(MovingWall(m, v) for m in parts)

    def __repr__(self) -> str:
        return f"MovingWall({self.wall!r}, velocity={self.velocity.tolist()})"

    def __getattr__(self, name: str) -> Any:
        # the wall at time 0 offers what W₀ offers (normal, offset, vertices, …)
        if name.startswith("_") or name in ("wall", "velocity", "dim"):
            raise AttributeError(name)
        return getattr(self.wall, name)

    def at(self, step: float) -> Wall:
        """The fixed wall ``W₀ + step·v`` at time ``step``.

        Parameters
        ----------
        step : float
            The plant's time in steps (an integer in the planners; any finite number).

        Returns
        -------
        Wall
            ``W₀`` itself at time 0 (or with zero velocity), else the translated wall
            (:func:`translated`); the same object for the same time (cached).

        Raises
        ------
        InvalidInputError
            If ``step`` is not a finite number.
        """
        if isinstance(step, (bool, np.bool_)) or not isinstance(
                step, (int, float, np.integer, np.floating)) or not np.isfinite(step):
            raise InvalidInputError(f"step must be a finite number, got {step!r}",
                                    argument="step")
        t = float(step)
        hit = self._at.get(t)
        if hit is not None:
            self._at.move_to_end(t)
            return hit
        out = _translated(self.wall, t * self.velocity)
        self._at[t] = out
        while len(self._at) > AT_CACHE_SIZE:
            self._at.popitem(last=False)
        return out

    @property
    def members(self) -> tuple[Wall, ...]:
        """``(self,)`` for a convex ``W₀``; one moving wall per member of a union."""
        return self._members

    @property
    def capabilities(self) -> frozenset[str]:
        """Those of ``W₀``."""
        return self.wall.capabilities

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray]:
        """Those of ``W₀``."""
        return self.wall.inequalities

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        """Those of ``W₀``."""
        return self.wall.equalities

    def project(self, points: ArrayLike) -> np.ndarray:
        """Nearest points of ``W₀`` (the wall at time 0).

        Parameters
        ----------
        points : array_like, shape (k,) or (N, k)
            One point or ``N`` points.

        Returns
        -------
        numpy.ndarray
            ``W₀.project(points)``.
        """
        return self.wall.project(points)

    def min_dot(self, directions: ArrayLike) -> np.ndarray | float:
        """``min_{y∈W₀} aᵀy`` (the wall at time 0).

        Parameters
        ----------
        directions : array_like, shape (k,) or (N, k)
            One direction or ``N`` directions.

        Returns
        -------
        float or numpy.ndarray
            ``W₀.min_dot(directions)``.
        """
        return self.wall.min_dot(directions)


def is_moving(wall: object) -> bool:
    """Whether ``wall`` (a wall or a union) has a moving member with a non-zero velocity.

    Parameters
    ----------
    wall : object
        A wall, or anything else (``False``).

    Returns
    -------
    bool
        Some member is a :class:`MovingWall` whose velocity is not zero.
    """
    if not isinstance(wall, Wall):
        return False
    return any(isinstance(m, MovingWall) and bool(np.any(m.velocity)) for m in wall.members)


def wall_at(wall: Wall, step: float) -> Wall:
    """The fixed wall of ``wall`` at time ``step``: each moving member at that time.

    Parameters
    ----------
    wall : Wall
        A wall or a union, fixed or with moving members.
    step : float
        The plant's time in steps.

    Returns
    -------
    Wall
        ``wall`` itself when nothing in it moves (so fixed problems measure the very
        same objects); a moving wall's :meth:`MovingWall.at`; a union of the members
        at that time (the same object for the same time).
    """
    if not is_moving(wall):
        return wall
    if isinstance(wall, MovingWall):
        return wall.at(step)
    cache = _UNIONS_AT.get(wall)
    if cache is None:
        cache = _UNIONS_AT[wall] = OrderedDict()
    t = float(step)
    hit = cache.get(t)
    if hit is not None:
        return hit
    out = Walls([m.at(t) if isinstance(m, MovingWall) else m for m in wall.members])
    cache[t] = out
    while len(cache) > AT_CACHE_SIZE:
        cache.popitem(last=False)
    return out
