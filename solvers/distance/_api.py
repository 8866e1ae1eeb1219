r"""Exact and approximate distances between ellipsoids and walls.

``d(E, W) = min_{x∈E, y∈W} ‖x − y‖`` for ``E = E(c, X)`` and a wall ``W``
(a :class:`~formulations.geometry.Walls` union takes the minimum over members).

The batched functions are the primitives (the planner scores a whole tree level
in one call); :func:`exact_distance` and :func:`approximate_distance` are thin
wrappers on a batch of one.

Exact methods (``method=``): ``"closed_form"`` (half-planes, lines),
``"edges"`` and ``"dual"`` (2-D segments and convex polygons), ``"socp"`` (the
cvxpy + Clarabel reference; any convex wall and dimension) and ``"auto"`` (the
fastest that accepts the wall). Approximations: ``"center"`` (optimistic),
``"ball"`` (``≤`` exact) and ``"sampled"`` (``≥`` exact).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import cast

import numpy as np

from formulations.distance import batch_sqrt
from formulations.geometry import HalfPlane, Line, Wall
from formulations.structured_distance import structured_closed_form, structured_socp
from setnmpc.ellipsoid import Ellipsoid
from setnmpc.ellipsotope import Ellipsotope
from setnmpc.errors import (
    BatchError,
    DimensionError,
    InvalidInputError,
    InvalidTypeError,
    SolverError,
)
from setnmpc.validation import as_bool

from ._backends import (
    FAILED,
    INACCURATE,
    OPTIMAL,
    DistanceBackend,
    Ellipsoids,
    _exact_backends_for,
    backend,
    backend_names,
    closed_form_ranks_first,
)

#: A method argument: a registered name (``"auto"`` included) or a backend instance.
Method = str | DistanceBackend

__all__ = ["DistanceAccuracyWarning", "DistanceBatch", "DistanceSolverError",
           "approximate_distance", "approximate_distance_batch", "exact_distance",
           "exact_distance_batch"]

_SEVERITY = {OPTIMAL: 0, INACCURATE: 1, FAILED: 2}


class DistanceSolverError(SolverError):
    """A distance backend failed or was not accurate where it had to be.

    The message names solver, status and a reproducer; the fields ``status``
    (ours: ``"failed"`` or ``"inaccurate"``, or the backend's own), ``method``,
    ``solver`` and ``batch_index`` (the first item concerned) carry the same.

    Parameters
    ----------
    message : str
        What failed, for people.
    status : str, optional
        ``"failed"``, ``"inaccurate"`` or the backend's own status.
    method : str, optional
        The distance method that ran.
    solver : str, optional
        Its numerical engine (e.g. ``"Clarabel"``).
    batch_index : int, optional
        The first item of the batch concerned.
    """


class DistanceAccuracyWarning(UserWarning):
    """A distance was computed but its solver reported it as inaccurate."""


@dataclass(frozen=True)
class DistanceBatch:
    """Distances of ``B`` ellipsoids to one wall, with their diagnostics.

    Attributes
    ----------
    distances : ndarray, shape (B,)
        ``d(Eᵢ, W)`` (0 when they touch or overlap).
    ellipsoid_points, wall_points : ndarray, shape (B, k)
        A closest pair ``xᵢ ∈ Eᵢ``, ``yᵢ ∈ W`` (equal witness points at distance 0).
        For ``"ball"`` the ellipsoid point lies on the bounding ball.
    status : ndarray of str, shape (B,)
        ``"optimal"`` or ``"inaccurate"`` per item (failures raise).
    method : str
        The method(s) used, e.g. ``"edges"``, or ``"socp→edges (fallback)"``.
    fallback : ndarray of bool, shape (B,)
        Items recomputed by the next exact method after an inaccurate solve.
    """

    distances: np.ndarray
    ellipsoid_points: np.ndarray
    wall_points: np.ndarray
    status: np.ndarray
    method: str
    fallback: np.ndarray

    def __len__(self) -> int:
        return len(self.distances)


def _validate(centers: object, shapes: object, wall: object) -> Ellipsoids:
    if not isinstance(wall, Wall):
        raise InvalidTypeError(f"wall must be a formulations Wall, got {type(wall).__name__}",
                               argument="wall")
    arrays = {}
    for name, value in (("centers", centers), ("shapes", shapes)):
        try:
            arrays[name] = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as err:
            raise InvalidTypeError(f"{name} must be an array of numbers (not ragged, no "
                                   f"strings), got {type(value).__name__}",
                                   argument=name) from err
    c, x = arrays["centers"], arrays["shapes"]
    if c.ndim != 2 or c.shape[1] != wall.dim:
        raise DimensionError(f"centers must have shape (B, {wall.dim}) to match the wall, "
                             f"got {c.shape}", argument="centers")
    if x.shape != (len(c), wall.dim, wall.dim):
        raise DimensionError(f"shapes must have shape ({len(c)}, {wall.dim}, {wall.dim}), "
                             f"got {x.shape}", argument="shapes")
    for name, arr in (("centers", c), ("shapes", x)):
        finite = np.all(np.isfinite(arr), axis=tuple(range(1, arr.ndim)))  # (B,); B may be 0
        if not np.all(finite):
            raise BatchError(f"{name} contains NaN or inf", argument=name,
                             batch_index=int(np.flatnonzero(~finite)[0]))
    # relative to each shape's own scale, no absolute floor (which would pass any
    # asymmetry or negative eigenvalue of a small shape), as setnmpc.Ellipsoid
    scale = np.max(np.abs(x), axis=(1, 2)) if len(x) else np.ones(0)
    asym = np.max(np.abs(x - np.swapaxes(x, 1, 2)), axis=(1, 2)) if len(x) else np.zeros(0)
    if np.any(asym > 1e-8 * scale):
        i = int(np.argmax(asym > 1e-8 * scale))
        raise BatchError(f"shapes must be symmetric (item {i})", batch_index=i,
                         argument="shapes")
    x = 0.5 * (x + np.swapaxes(x, 1, 2))
    k = wall.dim
    if len(x):
        semi, axes, root, low = batch_sqrt(x, return_min_eigenvalue=True)
        bad = low < -1e-8 * scale
        if np.any(bad):
            i = int(np.argmax(bad))
            raise BatchError("shapes must be positive semi-definite "
                             f"(item {i} has eigenvalue {low[bad][0]:.3g})", batch_index=i,
                             argument="shapes")
    else:
        semi, axes, root = np.zeros((0, k)), np.zeros((0, k, k)), np.zeros((0, k, k))
    # Rebuild X = L Lᵀ after the rank cut, so every method sees the same set as
    # setnmpc.Ellipsoid (semi-axes below the cut are exactly zero).
    return Ellipsoids(c, np.einsum("bij,bkj->bik", root, root), semi, axes, root)


def _resolve(method: object, wall: Wall, candidates: list[str]) -> DistanceBackend:
    """The backend for ``method``: ``"auto"``'s first candidate, a name, or an instance."""
    if isinstance(method, DistanceBackend):
        return method
    if not isinstance(method, str):
        raise InvalidTypeError("method must be a method name or a DistanceBackend instance, "
                               f"got {type(method).__name__}", argument="method")
    if method == "auto":
        if not candidates:
            raise InvalidInputError(f"no installed exact method accepts {wall!r} (its "
                                    "capabilities: "
                                    f"{sorted(wall.capabilities) or 'none'})")
        method = candidates[0]
    return backend(method)


def _reproducer(batch: Ellipsoids, i: int, wall: Wall, method: str) -> str:
    return (f"exact_distance(Ellipsoid(center={batch.centers[i].tolist()}, "
            f"shape={batch.shapes[i].tolist()}), {wall!r}, method={method!r})")


def _exact_convex(batch: Ellipsoids, wall: Wall, method: Method,
                  fallback: bool) -> DistanceBatch:
    candidates = _exact_backends_for(wall)
    b = _resolve(method, wall, candidates)
    if not b.exact:
        raise InvalidInputError(f"method {b.name!r} is an approximation; use approximate_distance",
                                argument='method')
    if not b.accepts(wall):
        raise InvalidInputError(f"method {b.name!r} does not accept {wall!r} (its capabilities: "
                                f"{sorted(wall.capabilities) or 'none'}); "
                                f"exact methods for it: {candidates}", argument='method')
    raw = b.compute(batch, wall)
    status = b.fold_status(raw.raw_status)
    failed = np.flatnonzero(status == FAILED)
    if failed.size:
        i = int(failed[0])
        raise DistanceSolverError(
            f"distance backend {b.name!r} (solver {b.solver}) "
            f"returned status {raw.raw_status[i]!r} for {failed.size} of {len(status)} items; "
            f"reproduce with {_reproducer(batch, i, wall, b.name)}",
            status=str(raw.raw_status[i]), method=b.name, solver=b.solver, batch_index=i)
    used = np.zeros(len(status), dtype=bool)
    d, x, y = raw.distances.copy(), raw.ellipsoid_points.copy(), raw.wall_points.copy()
    label = b.name
    inexact = np.flatnonzero(status == INACCURATE)
    rest = [n for n in candidates if n != b.name]
    if fallback and inexact.size and rest:
        sub = Ellipsoids(*(getattr(batch, f)[inexact] for f in
                           ("centers", "shapes", "semi_axes", "axes", "sqrt")))
        second = _exact_convex(sub, wall, rest[0], fallback=False)
        d[inexact], x[inexact], y[inexact] = (second.distances, second.ellipsoid_points,
                                              second.wall_points)
        status[inexact] = second.status
        used[inexact] = True
        label = f"{b.name}→{second.method} (fallback)"
    return DistanceBatch(d, x, y, status.astype(str), label, used)


def _min_over_members(results: list[DistanceBatch]) -> DistanceBatch:
    if len(results) == 1:
        return results[0]
    dist = np.stack([r.distances for r in results])
    j = dist.argmin(axis=0)
    rows = np.arange(dist.shape[1])
    pick = lambda name: np.stack([getattr(r, name) for r in results])[j, rows]  # noqa: E731
    # A union is as trustworthy as its least accurate member.
    worst = np.max(np.stack([np.array([_SEVERITY[s] for s in r.status], dtype=int)
                             for r in results]), axis=0)  # int even for an empty batch
    status = np.array([OPTIMAL, INACCURATE, FAILED], dtype=object)[worst].astype(str)
    methods = " | ".join(dict.fromkeys(r.method for r in results))
    return DistanceBatch(dist[j, rows], pick("ellipsoid_points"), pick("wall_points"), status,
                         methods, np.any(np.stack([r.fallback for r in results]), axis=0))


def exact_distance_batch(centers: object, shapes: object, wall: Wall, method: Method = "auto",
                         fallback: bool = True, strict: bool = False) -> DistanceBatch:
    r"""Exact distances of ``B`` ellipsoids ``E(cᵢ, Xᵢ)`` to one wall.

    Parameters
    ----------
    centers : array_like, shape (B, k)
    shapes : array_like, shape (B, k, k)
        Symmetric PSD (singular allowed).
    wall : Wall
        Convex wall or :class:`~formulations.geometry.Walls` union (minimum over members).
    method : str or DistanceBackend
        ``"auto"`` (default) ranks every registered exact backend that accepts the
        member by its ``cost`` and takes the cheapest: closed forms for half-planes
        and lines, ``"edges"`` for bounded 2-D walls, the SOCP for any wall with
        inequalities (e.g. 3-D polytopes), a user's registered backend by its cost.
        Or a registered name (``"closed_form"``, ``"edges"``, ``"dual"``, ``"socp"``,
        a user's), or a :class:`~solvers.distance.DistanceBackend` instance (which
        need not be registered).
    fallback : bool
        Recompute items an SOCP reports as inaccurate with the next exact method
        (recorded in ``method`` and ``fallback`` of the result).
    strict : bool
        Raise instead of returning an item whose status is still ``"inaccurate"``
        after the fallback (what planners use: no inaccurate number reaches them).

    Returns
    -------
    DistanceBatch
        Without ``strict``, items may have status ``"inaccurate"``; check
        ``status`` before using their ``distances``.

    Raises
    ------
    TypeError, ValueError
        Bad input (names the argument) or a method that does not accept the wall.
    DistanceSolverError
        A backend failed, or (with ``strict``) an item stayed inaccurate; the
        message names solver, status and a reproducer, the fields carry them.

    Notes
    -----
    The SOCP is ``min t`` s.t. ``‖c + L v − y‖ ≤ t``, ``‖v‖ ≤ 1``, ``y ∈ W``; the
    closed form for a half-plane ``{nᵀy ≤ b}`` is ``max(0, nᵀc − b − √(nᵀXn))``.
    """
    fallback, strict = as_bool(fallback, "fallback"), as_bool(strict, "strict")
    return _exact(_validate(centers, shapes, wall), wall, method, fallback, strict)


def _exact(batch: Ellipsoids, wall: Wall, method: Method, fallback: bool,
           strict: bool = False) -> DistanceBatch:
    if not isinstance(method, (str, DistanceBackend)):
        raise InvalidTypeError("method must be a method name or a DistanceBackend instance, "
                               f"got {type(method).__name__}", argument="method")
    res = _min_over_members([_exact_convex(batch, w, method, fallback) for w in wall.members])
    if strict:
        _require_optimal(res, batch, wall, method)
    return res


def _require_optimal(res: DistanceBatch, batch: Ellipsoids, wall: Wall,
                     method: Method) -> None:
    """Raise :class:`DistanceSolverError` if an item is still not optimal after fallbacks."""
    inexact = np.flatnonzero(res.status != OPTIMAL)
    if inexact.size:
        i = int(inexact[0])
        raise DistanceSolverError(
            f"distance by {res.method!r} has status {res.status[i]!r} for {inexact.size} of "
            f"{len(res)} items and no other exact method could recompute them; reproduce "
            f"with {_reproducer(batch, i, wall, _name(method))} (full_output=True returns the "
            "inaccurate value with its status)",
            status=str(res.status[i]), method=res.method, batch_index=i)


def _name(method: Method) -> str:
    return method.name if isinstance(method, DistanceBackend) else method


def approximate_distance_batch(centers: object, shapes: object, wall: Wall,
                               method: Method = "center", **options: object) -> DistanceBatch:
    """Approximate distances of ``B`` ellipsoids to one wall.

    Parameters
    ----------
    centers, shapes, wall
        As in :func:`exact_distance_batch`.
    method : str or DistanceBackend
        ``"center"``: ``‖c − P_W(c)‖`` (EKF style, optimistic); ``"ball"``:
        ``max(0, ‖c − P_W(c)‖ − s_max)`` (never above the exact value);
        ``"sampled"``: minimum over boundary points (never below it); or an
        approximate backend instance (one that does not take unions whole is
        applied member by member).
    **options
        ``num_samples`` (default 64) and ``rng`` for ``"sampled"``.

    Returns
    -------
    DistanceBatch
    """
    return _approximate(_validate(centers, shapes, wall), wall, method, **options)


def _approximate(batch: Ellipsoids, wall: Wall, method: Method,
                 **options: object) -> DistanceBatch:
    if isinstance(method, DistanceBackend):
        be = method
    elif isinstance(method, str) and method in backend_names(exact=False):
        be = backend(method)
    else:
        raise InvalidInputError(f"method must be one of {backend_names(exact=False)} or an "
                                f"approximate DistanceBackend instance, got {method!r}",
                                argument='method')
    if be.exact:
        raise InvalidInputError(f"method {be.name!r} is exact; use exact_distance",
                                argument='method')
    be.check_options(options)
    members = (wall,) if be.handles_unions else wall.members
    results = []
    for member in members:
        if not be.accepts(member):
            raise InvalidInputError(f"method {be.name!r} does not accept {member!r} (its "
                                    f"capabilities: {sorted(member.capabilities) or 'none'})",
                                    argument='method')
        raw = be.compute(batch, member, **options)
        n = len(raw.distances)
        results.append(DistanceBatch(raw.distances, raw.ellipsoid_points, raw.wall_points,
                                     np.full(n, OPTIMAL), be.name, np.zeros(n, dtype=bool)))
    return _min_over_members(results)


def _single(ellipsoid: Ellipsoid, wall: Wall) -> Ellipsoids:
    """A batch of one from an already validated Ellipsoid (its cached square root)."""
    if not isinstance(ellipsoid, Ellipsoid):
        raise InvalidTypeError("ellipsoid must be a setnmpc Ellipsoid, got "
                               f"{type(ellipsoid).__name__}",
                               argument='ellipsoid')
    if not isinstance(wall, Wall):
        raise InvalidTypeError(f"wall must be a formulations Wall, got {type(wall).__name__}",
                               argument='wall')
    if ellipsoid.dim != wall.dim:
        raise InvalidInputError(f"ellipsoid has dimension {ellipsoid.dim} but the wall {wall.dim} "
                                "(centers must match); project() the ellipsoid first",
                                argument='ellipsoid')
    root = ellipsoid.sqrt
    return Ellipsoids(ellipsoid.center[None], (root @ root.T)[None],
                      ellipsoid.semi_axes[None], ellipsoid.axes[None], root[None])


def _closed_form_single(ellipsoid: object, wall: object) -> float | None:
    """``max(0, nᵀc − b − √(nᵀXn))`` (``|nᵀc − b|`` for a line), minimum over the members.

    The scalar fast path of :func:`exact_distance` for half-planes and lines (exactly
    those classes); ``None`` for anything else, which takes the batched path and its
    checks and errors.
    """
    if type(ellipsoid) is not Ellipsoid or not isinstance(wall, Wall):
        return None
    members = wall.members
    if not all(type(m) is HalfPlane or type(m) is Line for m in members) or \
            ellipsoid.dim != wall.dim:
        return None
    # σ = ‖Lᵀn‖ from the cached factor, as the batched closed form: √(nᵀXn) loses
    # digits for a flat shape whose thin axis faces the wall
    center, root = ellipsoid.center, ellipsoid.sqrt
    best = np.inf
    for member in cast("list[HalfPlane | Line]", members):
        normal = member.normal
        gap = float(normal @ center) - member.offset
        if type(member) is Line:
            gap = abs(gap)
        best = min(best, max(0.0, gap - float(np.linalg.norm(root.T @ normal))))
    return best


def structured_distance(mean_set: Ellipsotope, wall: Wall, method: Method = "auto") -> float:
    """:func:`exact_distance` of a structured mean set (:class:`setnmpc.Ellipsotope`).

    Half-planes and lines in closed form from the support function (``"auto"`` or
    ``"closed_form"``), everything else (and ``"socp"``) by the SOCP with the
    generators' ``ξ`` and every term's ``v_j`` as variables
    (``formulations.structured_distance``); a union takes the minimum over its
    members.

    Parameters
    ----------
    mean_set : Ellipsotope
        The set, of the wall's dimension.
    wall : Wall
        The wall or union of walls.
    method : {"auto", "closed_form", "socp"}
        As for :func:`exact_distance`.

    Returns
    -------
    float
        The exact distance (0 when they touch).

    Raises
    ------
    DimensionError
        If the dimensions differ.
    ValueError
        If ``method`` is none of the above or ``"closed_form"`` for a wall without one.
    """
    if not isinstance(wall, Wall):
        raise InvalidTypeError(f"wall must be a Wall, got {type(wall).__name__}",
                               argument="wall")
    if mean_set.dim != wall.dim:
        raise DimensionError(f"mean_set has dimension {mean_set.dim}, the wall {wall.dim}",
                             argument="mean_set")
    if method not in ("auto", "closed_form", "socp"):
        raise InvalidInputError("method must be 'auto', 'closed_form' or 'socp' for a "
                                f"structured set, got {method!r}", argument="method")
    best = np.inf
    for member in wall.members:
        value = None if method == "socp" else structured_closed_form(mean_set, member)
        if value is None:
            if method == "closed_form":
                raise InvalidInputError(f"{type(member).__name__} has no closed-form distance",
                                        argument="method")
            value = structured_socp(mean_set, member)[0]
        best = min(best, value)
    return float(best)


def exact_distance(ellipsoid: Ellipsoid, wall: Wall, method: Method = "auto",
                   full_output: bool = False) -> float | DistanceBatch:
    """Exact ``d(E, W)`` for one ellipsoid: :func:`exact_distance_batch` on a batch of one.

    Parameters
    ----------
    ellipsoid : Ellipsoid
        ``E(c, X)``, in the wall's dimension (project a state set first).
    wall : Wall
        Convex wall or :class:`~formulations.Walls` union (minimum over members).
    method : str or DistanceBackend
        The exact method: ``"auto"``, a registered name or a backend instance (see
        :func:`exact_distance_batch`).
    full_output : bool
        Return the one-item :class:`DistanceBatch` (closest points, status, method)
        instead of the float.

    Returns
    -------
    float or DistanceBatch
        The distance, or the one-item :class:`DistanceBatch` when ``full_output``.

    Raises
    ------
    DistanceSolverError
        If the solver failed or, for a float result, if the distance is still
        inaccurate after the fallback to another exact method. With
        ``full_output`` an inaccurate result is returned with its status and a
        :class:`DistanceAccuracyWarning`.
    """
    full_output = as_bool(full_output, "full_output")
    if isinstance(ellipsoid, Ellipsotope):
        return structured_distance(ellipsoid, wall, method)
    if not full_output and (method == "closed_form"
                            or (method == "auto" and closed_form_ranks_first())):
        fast = _closed_form_single(ellipsoid, wall)
        if fast is not None:
            return fast
    res = _exact(_single(ellipsoid, wall), wall, method, fallback=True, strict=not full_output)
    if res.status[0] != OPTIMAL:
        warnings.warn(f"distance by {res.method!r} has status {res.status[0]!r}",
                      DistanceAccuracyWarning, stacklevel=2)
    return res if full_output else float(res.distances[0])


def approximate_distance(ellipsoid: Ellipsoid, wall: Wall, method: Method = "center",
                         full_output: bool = False, **options: object) -> float | DistanceBatch:
    """Approximate ``d(E, W)`` for one ellipsoid (see :func:`approximate_distance_batch`).

    Parameters
    ----------
    ellipsoid : Ellipsoid
        ``E(c, X)``, in the wall's dimension.
    wall : Wall
        Convex wall or :class:`~formulations.Walls` union.
    method : str or DistanceBackend
        The approximation (see :func:`approximate_distance_batch`).
    full_output : bool
        Return the one-item :class:`DistanceBatch` instead of the float.
    **options
        ``num_samples`` (default 64) and ``rng`` for ``"sampled"``.

    Returns
    -------
    float or DistanceBatch
    """
    full_output = as_bool(full_output, "full_output")
    res = _approximate(_single(ellipsoid, wall), wall, method, **options)
    return res if full_output else float(res.distances[0])
