"""Distance backends behind one small contract, and their registry.

A backend states what it can do as class attributes (``name``, ``requires``,
``dims``, ``exact``, ``cost``, ``modules``) and folds its solver's statuses into
three of ours with ``status_map``: ``"optimal"``, ``"inaccurate"``, ``"failed"``.
It accepts a wall by the wall's *capabilities* (:attr:`formulations.Wall.capabilities`:
``"halfspace"``, ``"hyperplane"``, ``"vertices"``, ``"inequalities"``), not by its
class, as cvxpy's conic solvers accept a problem by the constraint types they
support. :func:`backend` looks one up by name; :func:`exact_backends_for` ranks
every registered exact backend that accepts a wall, user backends included,
cheapest ``cost`` first.
"""

from __future__ import annotations

import functools
import importlib.util
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, cast

import numpy as np

from formulations.distance import BATCH_SIZES, distance_socp
from formulations.geometry import (
    HALFSPACE,
    HYPERPLANE,
    INEQUALITIES,
    VERTICES,
    HalfPlane,
    Line,
    Wall,
)
from formulations.polygon import PlanarView, planar_view
from setnmpc.errors import InvalidInputError, InvalidTypeError

from . import _exact as fx

OPTIMAL, INACCURATE, FAILED = "optimal", "inaccurate", "failed"

#: The ``cost`` of a backend that does not state one (between the 2-D edge methods
#: and the SOCP, so a user's exact backend is tried before the reference).
DEFAULT_COST = 100.0


@dataclass(frozen=True)
class Ellipsoids:
    """A validated batch: centres ``(B, k)``, shapes ``(B, k, k)`` and their square roots."""

    centers: np.ndarray
    shapes: np.ndarray
    semi_axes: np.ndarray
    axes: np.ndarray
    sqrt: np.ndarray


@dataclass(frozen=True)
class RawResult:
    """What a backend returns: numbers plus its own per-item status strings."""

    distances: np.ndarray
    ellipsoid_points: np.ndarray
    wall_points: np.ndarray
    raw_status: np.ndarray


class DistanceBackend(ABC):
    """Base class: one way of computing ``d(E, W)`` for a batch of ellipsoids."""

    #: Registry key and the ``method=`` string.
    name: ClassVar[str] = ""
    #: Wall capabilities the backend computes from: it accepts a convex wall that
    #: declares at least one of them (unions are split by the caller).
    requires: ClassVar[frozenset[str]] = frozenset()
    #: Dimensions handled (``None``: any).
    dims: ClassVar[tuple[int, ...] | None] = None
    #: Relative cost per distance; ``"auto"`` tries the cheapest accepting backend.
    cost: ClassVar[float] = DEFAULT_COST
    #: Whether the result is the exact distance (up to solver tolerance).
    exact: ClassVar[bool] = True
    #: The numerical engine, named in error messages.
    solver: ClassVar[str] = "numpy"
    #: Python modules the backend imports when it runs.
    modules: ClassVar[tuple[str, ...]] = ()
    #: Backend status → ``optimal`` / ``inaccurate`` / ``failed``.
    status_map: ClassVar[dict[str, str]] = {OPTIMAL: OPTIMAL}
    #: Takes a :class:`~formulations.geometry.Walls` union as a whole.
    handles_unions: ClassVar[bool] = False
    #: Keyword options :meth:`compute` takes (``None``: passed on unchecked, e.g. to
    #: a solver); any other keyword is refused with a ``TypeError`` naming it.
    options: ClassVar[tuple[str, ...] | None] = ()

    @classmethod
    def check_options(cls, options: dict[str, object]) -> None:
        """Raise ``TypeError`` for keyword options this backend does not take.

        :func:`~solvers.distance.approximate_distance_batch` calls it before
        :meth:`compute`. A backend whose ``options`` is ``None`` takes anything.

        Parameters
        ----------
        options : dict of str to object
            The keyword options given for :meth:`compute`.

        Raises
        ------
        TypeError
            For a keyword not in the backend's ``options`` (the message names the
            unknown ones and those it takes).
        """
        if cls.options is None:
            return
        unknown = sorted(set(options) - set(cls.options))
        if unknown:
            takes = ", ".join(cls.options) if cls.options else "no options"
            raise InvalidTypeError(f"distance method {cls.name!r} got unknown option(s) {unknown}; "
                                   f"it takes {takes}", argument='distance')

    @classmethod
    def is_installed(cls) -> bool:
        """Whether the required modules are importable (without importing them)."""
        return _installed(cls.modules)

    def accepts(self, wall: Wall) -> bool:
        """Whether this backend computes the distance to ``wall``.

        Parameters
        ----------
        wall : Wall
            A convex wall (or a union, for a backend that ``handles_unions``).

        Returns
        -------
        bool
            The dimension is handled and, unless the backend takes unions whole,
            the wall declares one of the capabilities in ``requires``.
        """
        if self.dims is not None and wall.dim not in self.dims:
            return False
        return self.handles_unions or bool(self.requires & wall.capabilities)

    @classmethod
    def fold_status(cls, raw: np.ndarray) -> np.ndarray:
        """Map raw statuses to ours; unknown statuses count as ``failed``.

        Parameters
        ----------
        raw : numpy.ndarray, shape (B,)
            The backend's own per-item statuses (``RawResult.raw_status``), looked
            up as strings in ``status_map``.

        Returns
        -------
        numpy.ndarray of object, shape (B,)
            ``"optimal"``, ``"inaccurate"`` or ``"failed"`` per item.
        """
        return np.array([cls.status_map.get(str(s), FAILED) for s in raw], dtype=object)

    @abstractmethod
    def compute(self, batch: Ellipsoids, wall: Wall, **options: Any) -> RawResult:
        """Distances for every ellipsoid of ``batch`` to ``wall``.

        Parameters
        ----------
        batch : Ellipsoids
            The validated batch (``Ellipsoids``):
            ``centers`` ``(B, k)``, symmetric PSD ``shapes`` ``(B, k, k)``, and their
            eigendecompositions, ``semi_axes`` ``(B, k)``, orthonormal ``axes``
            ``(B, k, k)`` and ``sqrt`` ``(B, k, k)``, ``L`` with ``L Lᵀ = X``.
        wall : Wall
            A wall the backend :meth:`accepts`: a convex member, or a whole
            :class:`~formulations.geometry.Walls` union for a backend that
            ``handles_unions``.
        **options
            Keyword options, checked by :meth:`check_options` against ``options``
            (the exact distance functions pass none).

        Returns
        -------
        RawResult
            Per item the ``distances`` ``(B,)``, the closest points
            ``ellipsoid_points`` and ``wall_points`` ``(B, k)``, and the backend's own
            ``raw_status`` ``(B,)``, folded by :meth:`fold_status`.
        """

    @staticmethod
    def _ok(d: np.ndarray, x: np.ndarray, y: np.ndarray) -> RawResult:
        return RawResult(d, x, y, np.full(len(d), OPTIMAL, dtype=object))


@functools.cache
def _installed(modules: tuple[str, ...]) -> bool:
    return all(importlib.util.find_spec(m) is not None for m in modules)


_REGISTRY: dict[str, type[DistanceBackend]] = {}


def register_backend(cls: type[DistanceBackend]) -> type[DistanceBackend]:
    """Class decorator adding a backend to the registry under ``cls.name``.

    ``cls`` is a :class:`DistanceBackend` subclass whose ``name`` is not empty, not
    ``"auto"`` and not registered yet.

    Returns
    -------
    type
        ``cls`` itself, now available by name to :func:`backend`, ``method=`` and
        ``"auto"`` (if exact, ranked by its ``cost``).

    Raises
    ------
    TypeError
        If ``cls`` is not a :class:`DistanceBackend` subclass.
    ValueError
        If its name is empty, ``"auto"`` or already registered.
    """
    # cls is described above, not under Parameters: numpydoc's validation drops a
    # first parameter named cls from the signature and would call the entry unknown
    if not (isinstance(cls, type) and issubclass(cls, DistanceBackend)):
        raise InvalidTypeError(f"register_backend takes a DistanceBackend subclass, got {cls!r}",
                               argument='cls')
    if not cls.name or cls.name in _REGISTRY or cls.name == "auto":
        raise InvalidInputError(f"backend name {cls.name!r} is empty, reserved or already "
                                "registered",
                                argument='cls')
    _REGISTRY[cls.name] = cls
    return cls


def backend(name: str) -> DistanceBackend:
    """An instance of the backend registered as ``name``.

    Parameters
    ----------
    name : str
        A registered backend name (:func:`backend_names`).

    Returns
    -------
    DistanceBackend
        A new instance of the class registered as ``name``.

    Raises
    ------
    ValueError
        For a name that is not registered (the message lists the registered ones).
    """
    if name not in _REGISTRY:
        raise InvalidInputError(f"method must be one of {sorted(_REGISTRY)}, got {name!r}",
                                argument='method')
    return _REGISTRY[name]()


def backend_names(exact: bool | None = None) -> list[str]:
    """Registered names (only exact or only approximate ones when ``exact`` is given).

    Parameters
    ----------
    exact : bool, optional
        ``True`` for the exact backends, ``False`` for the approximations, ``None``
        (default) for all, in the order they were registered.

    Returns
    -------
    list of str
        The names, in the order they were registered (installed or not).

    Raises
    ------
    InvalidTypeError
        If ``exact`` is neither ``None`` nor a bool.
    """
    if exact is not None and not isinstance(exact, (bool, np.bool_)):
        raise InvalidTypeError(f"exact must be True, False or None, got {exact!r}",
                               argument="exact")
    return [n for n, c in _REGISTRY.items() if exact is None or c.exact == exact]


def exact_backends_for(wall: Wall) -> list[str]:
    """Installed exact backends accepting ``wall``, cheapest ``cost`` first.

    Every registered backend is ranked, user ones included; ties keep the order of
    registration.

    Parameters
    ----------
    wall : Wall
        A convex wall (a union's members are asked one by one by the caller).

    Returns
    -------
    list of str
        The names of the exact backends whose modules are importable and that
        :meth:`~DistanceBackend.accepts` the wall, ordered by ``cost``; empty when
        none does.

    Raises
    ------
    InvalidTypeError
        If ``wall`` is not a :class:`~formulations.Wall`.
    """
    if not isinstance(wall, Wall):
        raise InvalidTypeError(f"wall must be a formulations Wall, got {type(wall).__name__}",
                               argument="wall")
    return _exact_backends_for(wall)


def _exact_backends_for(wall: Wall) -> list[str]:
    """The kernel of :func:`exact_backends_for`: ``wall`` is a :class:`Wall` (not checked)."""
    ranked = sorted(_REGISTRY.items(), key=lambda item: item[1].cost)  # stable
    return [n for n, cls in ranked
            if cls.exact and cls.is_installed() and cls().accepts(wall)]


def closed_form_ranks_first() -> bool:
    """Whether ``"auto"`` tries ``"closed_form"`` before every other exact backend.

    Returns
    -------
    bool
        ``False`` once a user registers an exact backend at least as cheap, so the
        scalar fast path of :func:`~solvers.distance.exact_distance` steps aside.
    """
    own = _REGISTRY["closed_form"].cost
    return all(cls.cost > own for n, cls in _REGISTRY.items() if cls.exact and n != "closed_form")


@register_backend
class ClosedFormBackend(DistanceBackend):
    """``max(0, nᵀc − b − √(nᵀXn))`` (half-plane) and ``max(0, |nᵀc − b| − √(nᵀXn))`` (line)."""

    name = "closed_form"
    requires = frozenset({HALFSPACE, HYPERPLANE})
    cost = 1.0

    def compute(self, batch: Ellipsoids, wall: Wall, **options: object) -> RawResult:
        # a "halfspace" or "hyperplane" wall has the attributes normal and offset
        if HALFSPACE in wall.capabilities:
            return self._ok(*fx.halfplane_closed_form(batch.centers, batch.sqrt,
                                                      cast(HalfPlane, wall)))
        return self._ok(*fx.line_closed_form(batch.centers, batch.sqrt, cast(Line, wall)))


class _PlanarBackend(DistanceBackend):
    """What the edge method and the dual share: bounded 2-D walls, by vertices."""

    requires = frozenset({VERTICES, INEQUALITIES})
    dims = (2,)

    def accepts(self, wall: Wall) -> bool:
        """A bounded 2-D wall with vertices, or inequalities to enumerate them from.

        Parameters
        ----------
        wall : Wall
            A convex wall.

        Returns
        -------
        bool
            Whether :func:`~formulations.polygon.planar_view` describes it.
        """
        return super().accepts(wall) and planar_view(wall) is not None


@register_backend
class EdgesBackend(_PlanarBackend):
    """Exact 2-D segment/polygon distance from line closed forms and end-point projections."""

    name = "edges"
    cost = 10.0

    def compute(self, batch: Ellipsoids, wall: Wall, **options: object) -> RawResult:
        return self._ok(*fx.edges_2d(batch.centers, batch.sqrt, batch.semi_axes, batch.axes,
                                     _view(wall)))


@register_backend
class DualBackend(_PlanarBackend):
    """The separating-direction dual, exact in 2-D (see :func:`distance_exact.dual_2d`)."""

    name = "dual"
    cost = 20.0

    def compute(self, batch: Ellipsoids, wall: Wall, **options: object) -> RawResult:
        return self._ok(*fx.dual_2d(batch.centers, batch.sqrt, batch.semi_axes, batch.axes,
                                    _view(wall)))


@register_backend
class SOCPBackend(DistanceBackend):
    """The reference: the batched cvxpy SOCP solved by Clarabel (any convex wall, any dim)."""

    name = "socp"
    options = None          # Clarabel settings, passed on to the solver
    requires = frozenset({INEQUALITIES})
    cost = 1000.0
    modules = ("cvxpy", "clarabel")
    solver = "CLARABEL (via cvxpy)"
    status_map: ClassVar[dict[str, str]] = {"optimal": OPTIMAL,
                                            "optimal_inaccurate": INACCURATE}

    def compute(self, batch: Ellipsoids, wall: Wall, **options: object) -> RawResult:
        n, k = batch.centers.shape
        d, x, y = np.empty(n), np.empty((n, k)), np.empty((n, k))
        status = np.empty(n, dtype=object)
        start = 0
        while start < n:
            size = next((s for s in BATCH_SIZES if s >= n - start), BATCH_SIZES[-1])
            stop = min(start + size, n)
            c, root = _padded(batch.centers[start:stop], batch.sqrt[start:stop], size)
            res = distance_socp(wall, size).solve(c, root, **options)
            if self.status_map.get(res.status) == INACCURATE:
                # One retry with Clarabel's iterative refinement back on.
                res = distance_socp(wall, size).solve(
                    c, root, **{**options, "iterative_refinement_enable": True})
            m = stop - start
            d[start:stop], x[start:stop] = res.distances[:m], res.ellipsoid_points[:m]
            y[start:stop], status[start:stop] = res.wall_points[:m], res.status
            if self.status_map.get(res.status) == INACCURATE:
                # The batch status is all-or-nothing; certify items one by one.
                sl = slice(start, stop)
                ok = certified(batch.centers[sl], batch.sqrt[sl], x[sl], y[sl], wall)
                status[sl] = np.where(ok, "optimal", res.status)
            start = stop
        return RawResult(d, x, y, status)


def _view(wall: Wall) -> PlanarView:
    view = planar_view(wall)
    if view is None:
        raise InvalidInputError(f"{wall!r} is not a bounded 2-D wall with vertices")
    return view


def certified(centers: np.ndarray, sqrt: np.ndarray, x: np.ndarray, y: np.ndarray,
              wall: Wall, rtol: float = 1e-9) -> np.ndarray:
    r"""Per-item optimality certificate from weak duality.

    For any unit ``a``, ``φ(a) = min_{y∈W} aᵀy − aᵀc − √(aᵀXa) ≤ d(E, W) ≤ ‖x − y‖``
    for a feasible pair ``(x, y)``. With ``a = (y − x)/‖y − x‖`` the gap
    ``‖x − y‖ − max(φ(a), 0)`` certifies the item when it is at most
    ``rtol (‖x − y‖ + s)``, ``s = max(‖L‖_F, ‖c − P_W(c)‖)`` the item's own scale
    (the SOCP's frame): relative at every scale, where an absolute ``1 +`` would
    certify anything below ``rtol``.
    """
    gap_vec = y - x
    dist = np.linalg.norm(gap_vec, axis=1)
    a = gap_vec / np.where(dist > 0, dist, 1.0)[:, None]
    lower = (np.atleast_1d(wall.min_dot(a)) - np.einsum("bi,bi->b", a, centers)
             - np.linalg.norm(np.einsum("bji,bj->bi", sqrt, a), axis=1))
    scale = np.maximum(np.linalg.norm(sqrt, axis=(1, 2)),
                       np.linalg.norm(centers - wall.project(centers), axis=1))
    return dist - np.maximum(lower, 0.0) <= rtol * (dist + scale)


def _padded(centers: np.ndarray, sqrt: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Pad a chunk to the compiled batch size with copies of its first ellipsoid."""
    m = len(centers)
    if m == size:
        return centers, sqrt
    return (np.concatenate([centers, np.repeat(centers[:1], size - m, axis=0)]),
            np.concatenate([sqrt, np.repeat(sqrt[:1], size - m, axis=0)]))


@register_backend
class CenterBackend(DistanceBackend):
    """Centre distance ``min_{y∈W} ‖c − y‖`` (what an EKF controller uses; optimistic)."""

    name = "center"
    exact = False
    handles_unions = True

    def compute(self, batch: Ellipsoids, wall: Wall, **options: object) -> RawResult:
        y = wall.project(batch.centers)
        return self._ok(np.linalg.norm(batch.centers - y, axis=1), batch.centers.copy(), y)


@register_backend
class BallBackend(DistanceBackend):
    """Bounding ball: ``max(0, ‖c − P_W(c)‖ − s_max)`` — never larger than the exact value.

    The ellipsoid point is on the bounding ball ``B(c, s_max) ⊇ E``, not
    necessarily on ``E``.
    """

    name = "ball"
    exact = False
    handles_unions = True

    def compute(self, batch: Ellipsoids, wall: Wall, **options: object) -> RawResult:
        c = batch.centers
        y = wall.project(c)
        dc = np.linalg.norm(c - y, axis=1)
        radius = batch.semi_axes.max(axis=1)
        step = np.minimum(radius, dc) / np.where(dc > 0, dc, 1.0)
        return self._ok(np.maximum(dc - radius, 0.0), c + step[:, None] * (y - c), y)


@register_backend
class SampledBackend(DistanceBackend):
    """Minimum over ``num_samples`` boundary points ``c + L u`` — never smaller than exact.

    In 2-D ``u = (cos θ, sin θ)`` on an even angle grid; in higher dimensions ``u``
    are unit vectors drawn from ``rng`` (default seed 0, so results are repeatable).
    """

    name = "sampled"
    options = ("num_samples", "rng")
    exact = False
    handles_unions = True

    def compute(self, batch: Ellipsoids, wall: Wall, num_samples: int = 64,
                rng: object = 0, **options: object) -> RawResult:
        from setnmpc.validation import as_int, as_rng

        n, k = batch.centers.shape
        num_samples = as_int(num_samples, "num_samples", minimum=3)
        generator = as_rng(rng)  # checked even where unused (2-D samples a fixed grid)
        if k == 2:
            theta = np.linspace(0.0, 2.0 * np.pi, num_samples, endpoint=False)
            u = np.column_stack([np.cos(theta), np.sin(theta)])
        else:
            u = generator.standard_normal((num_samples, k))
            u /= np.linalg.norm(u, axis=1, keepdims=True)
        pts = batch.centers[:, None, :] + np.einsum("bij,mj->bmi", batch.sqrt, u)
        proj = wall.project(pts.reshape(-1, k)).reshape(n, num_samples, k)
        dist = np.linalg.norm(pts - proj, axis=2)
        j = dist.argmin(axis=1)
        rows = np.arange(n)
        return self._ok(dist[rows, j], pts[rows, j], proj[rows, j])
