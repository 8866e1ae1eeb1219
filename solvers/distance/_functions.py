"""Distance functions for planners: method names mapped to batched distance calls.

A planner's reward asks ``distance(centers (B, k), shapes (B, k, k), wall) -> (B,)``;
this module turns a method name of :mod:`solvers.distance` into such a function
and counts how many distances it evaluated.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from formulations.wall_base import Wall
from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError

from ._api import approximate_distance_batch, exact_distance_batch
from ._backends import DistanceBackend, backend_names

DistanceFunction = Callable[[np.ndarray, np.ndarray, Wall], np.ndarray]


def exact_methods() -> list[str]:
    """Names of the exact methods, ``"auto"`` first.

    Returns
    -------
    list of str
        ``"auto"``, then every registered exact backend's name in the order of
        registration (installed or not, user backends included).
    """
    return ["auto", *backend_names(exact=True)]


def is_exact(method: object) -> bool:
    """Whether ``method`` names an exact distance method.

    Parameters
    ----------
    method : object
        A method name or a :class:`DistanceBackend` instance (anything else, a
        callable included, is not exact).

    Returns
    -------
    bool
        ``method`` is ``"auto"``, a registered exact backend's name, or an exact
        backend instance.
    """
    if isinstance(method, DistanceBackend):
        return bool(method.exact)
    return isinstance(method, str) and method in exact_methods()


def distance_function(method: str | DistanceBackend | DistanceFunction) -> DistanceFunction:
    """``(centers, shapes, wall) -> distances`` for a method name or a callable.

    An exact method's function never returns an inaccurate solve: an item the
    fallback cannot make optimal raises :class:`~solvers.distance.DistanceSolverError`
    (a :class:`setnmpc.SolverError`).

    Parameters
    ----------
    method : str, DistanceBackend or callable
        An exact method (:func:`exact_methods`), an approximation (``"center"``,
        ``"ball"``, ``"sampled"``), a backend instance (exact or not, as it says),
        or a callable, whose results are checked (``_CheckedDistance``).

    Returns
    -------
    callable
        ``(centers (B, n), shapes (B, n, n), wall) -> distances (B,)``.

    Raises
    ------
    ValueError
        For an unknown method name.
    """
    if callable(method):
        return _CheckedDistance(method)
    if is_exact(method):
        def exact(centers: np.ndarray, shapes: np.ndarray, wall: Wall) -> np.ndarray:
            return exact_distance_batch(centers, shapes, wall, method=method,
                                        strict=True).distances
        return exact
    if isinstance(method, DistanceBackend) or method in backend_names(exact=False):
        def approx(centers: np.ndarray, shapes: np.ndarray, wall: Wall) -> np.ndarray:
            return approximate_distance_batch(centers, shapes, wall, method=method).distances
        return approx
    names = exact_methods() + backend_names(exact=False)
    raise InvalidInputError(f"distance must be one of {names} or a callable, got {method!r}",
                            argument='distance')


class _CheckedDistance:
    """A user's distance callable whose every result is checked at the boundary.

    ``function(centers, shapes, wall)`` must return ``B`` real numbers for ``B``
    ellipsoids (shape ``(B,)``; a 0-D value, a wrong length, strings or complex
    numbers are refused naming ``distance``), so a bad callable fails where it is
    called instead of deep inside a planner. Non-finite values pass: the planners
    refuse them with the plan's context (:class:`~setnmpc.errors.PlanningError`).
    """

    def __init__(self, function: DistanceFunction) -> None:
        self.function = function
        self.__name__ = getattr(function, "__name__", type(function).__name__)

    def __call__(self, centers: np.ndarray, shapes: np.ndarray, wall: Wall) -> np.ndarray:
        """``function(centers, shapes, wall)`` as a float array of shape ``(B,)``.

        Raises
        ------
        InvalidTypeError
            When the result is not an array of real numbers.
        DimensionError
            When it does not have shape ``(B,)``.
        """
        out = self.function(centers, shapes, wall)
        name = self.__name__
        wrong = InvalidTypeError(f"distance {name!r} must return an array of real numbers, "
                                 f"got {type(out).__name__}", argument="distance")
        try:
            raw = np.asarray(out)
        except (TypeError, ValueError) as err:  # ragged
            raise wrong from err
        if np.iscomplexobj(raw):
            raise InvalidTypeError(f"distance {name!r} returned complex numbers",
                                   argument="distance")
        try:
            arr = raw.astype(float)
        except (TypeError, ValueError) as err:
            raise wrong from err
        if arr.shape != (len(centers),):
            raise DimensionError(f"distance {name!r} must return shape ({len(centers)},) for "
                                 f"{len(centers)} ellipsoids, got {arr.shape}",
                                 argument="distance")
        return arr


class CountingDistance:
    """Wraps a distance function and counts the distances it evaluated.

    Parameters
    ----------
    function : callable
        ``(centers, shapes, wall) -> distances``, the function counted; the number
        of distances it evaluated is in the attribute ``count``.

    Raises
    ------
    InvalidTypeError
        If ``function`` is not callable.
    """

    def __init__(self, function: DistanceFunction) -> None:
        if not callable(function):
            raise InvalidTypeError("function must be a distance function (centers, shapes, wall) "
                                   f"-> distances, got {type(function).__name__}",
                                   argument="function")
        self.function = function
        self.count = 0

    def __call__(self, centers: np.ndarray, shapes: np.ndarray, wall: Wall) -> np.ndarray:
        """Evaluate and count ``len(centers)`` distances (skips empty batches).

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, k)
            Centres of the ellipsoids.
        shapes : numpy.ndarray, shape (B, k, k)
            Their shapes.
        wall : Wall
            The wall the distances are measured to.

        Returns
        -------
        numpy.ndarray, shape (B,)
            What the wrapped function returns; an empty array, without calling it,
            for ``B = 0``. ``count`` grows by ``B`` before the call, so a call that
            raises is counted too.
        """
        if len(centers) == 0:
            return np.zeros(0)
        self.count += len(centers)
        return self.function(centers, shapes, wall)
