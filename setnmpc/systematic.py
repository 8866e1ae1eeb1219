"""Systematic-error models a user names: new every step, constant, or slowly drifting.

The paper's model is one bounded error per step (:class:`PerStep`). Many real
errors are not like that: a miscalibrated steering angle or a badly surveyed
landmark keeps its value for the whole run (:class:`Constant`), a temperature-
driven offset moves slowly inside its bound (:class:`Drift`). The structured set
filter (:class:`setnmpc.StructuredSetFilter`) carries each kind exactly:

- ``PerStep(E(d̂, D))``: a new ``d_k ∈ E(d̂, D)`` at every step, entering the mean
  set as the term ``B_d D^{1/2}`` of that step (folded away later);
- ``Constant(bound)``: one unknown value for the whole run, carried as an error
  state with identity dynamics whose set is the bound forever (box: generators
  ``diag(h)``; ellipsoid: a persistent term ``D^{1/2}``), never folded;
  ``Constant(bound, learn=True)`` is also learned from the data
  (``setnmpc.learning``);
- ``Drift(bound, rate)``: ``|d_{k+1,i} − d_{k,i}| ≤ rate_i`` and
  ``|d_{k,i} − d̂_i| ≤ h_i``: an error state whose per-step increment is a term
  (a segment per component), with the amplitude bound kept by a sound intersection
  (see :func:`setnmpc.structured_prediction.clamp_drift`). A drift is not learned:
  what the data say about it ages at ``rate`` per step (see ``setnmpc.learning``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .ellipsoid import Ellipsoid
from .errors import DimensionError, InvalidInputError, InvalidTypeError
from .validation import as_float_array, as_vector, check_finite


@dataclass(frozen=True)
class Box:
    """The box ``{ d : |d_i − d̂_i| ≤ h_i }``.

    Parameters
    ----------
    center : array_like, shape (r,)
        ``d̂``.
    half_widths : array_like, shape (r,)
        ``h ≥ 0`` (finite).

    Raises
    ------
    ValueError
        If ``center`` is empty, or the half-widths are negative, not finite or of
        another length.
    """

    center: np.ndarray
    half_widths: np.ndarray

    def __init__(self, center: object, half_widths: object) -> None:
        c = as_vector(center, "center")
        if c.size == 0:
            raise InvalidInputError("a Box needs at least one component: center is empty",
                                    argument="center")
        h = as_vector(half_widths, "half_widths", c.size)
        if np.any(h < 0):
            raise InvalidInputError(f"half_widths must be >= 0, got {h.tolist()}",
                                    argument="half_widths")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "half_widths", h)

    @property
    def dim(self) -> int:
        """``r``."""
        return int(self.center.size)

    def root(self) -> np.ndarray:
        """The generators of the box: ``d = d̂ + diag(h) ξ``, ``|ξ_i| ≤ 1``.

        Returns
        -------
        numpy.ndarray, shape (r, r)
            ``diag(h)``.
        """
        return np.diag(self.half_widths)

    def bounding_shape(self) -> np.ndarray:
        """The trace-optimal ellipsoid around the box.

        Returns
        -------
        numpy.ndarray, shape (r, r)
            ``(Σ h_i) diag(h_i)``, the minimum-trace shape of an ellipsoid containing the box.
        """
        return float(np.sum(self.half_widths)) * np.diag(self.half_widths)


Bound = Ellipsoid | Box


def _as_bound(bound: object, name: str) -> Bound:
    if isinstance(bound, (Ellipsoid, Box)):
        return bound
    raise InvalidTypeError(f"{name} must be an Ellipsoid or a Box, got {type(bound).__name__}",
                           argument=name)


@dataclass(frozen=True)
class PerStep:
    """A new unknown value ``d_k ∈ E(d̂, D)`` at every step (the paper's model).

    Parameters
    ----------
    bound : Ellipsoid
        ``E(d̂, D)``.

    Raises
    ------
    InvalidTypeError
        When ``bound`` is not an :class:`~setnmpc.Ellipsoid`.
    """

    bound: Ellipsoid

    def __post_init__(self) -> None:
        if not isinstance(self.bound, Ellipsoid):
            raise InvalidTypeError("bound must be an Ellipsoid, got "
                                   f"{type(self.bound).__name__}", argument="bound")

    @property
    def dim(self) -> int:
        """The number of error components."""
        return self.bound.dim


@dataclass(frozen=True)
class Constant:
    """One unknown value for the whole run, inside ``bound`` (a box or an ellipsoid).

    Parameters
    ----------
    bound : Box or Ellipsoid
        Where the value lies.
    learn : bool, optional
        ``False`` (default): the value is *carried* — its set is ``bound`` for the
        whole run. ``True``: it is also *learned* from the innovations (the two-stage
        bias filter, ``setnmpc.learning``): the filter reports the set of the
        value shrunk by the data at its ``learning_confidence``; directions the
        data do not see keep ``bound`` exactly.

    Raises
    ------
    InvalidTypeError
        When ``bound`` is not a :class:`Box` or an :class:`~setnmpc.Ellipsoid`, or
        ``learn`` is not a bool.
    """

    bound: Bound
    learn: bool = False

    def __post_init__(self) -> None:
        _as_bound(self.bound, "bound")
        if not isinstance(self.learn, (bool, np.bool_)):
            raise InvalidTypeError(f"learn must be a bool, got {type(self.learn).__name__}",
                                   argument="learn")

    @property
    def dim(self) -> int:
        """The number of error components."""
        return self.bound.dim

    @property
    def center(self) -> np.ndarray:
        """The bound's centre ``d̂``."""
        return self.bound.center

    def root(self) -> np.ndarray:
        """The generator matrix ``Π`` with ``d = d̂ + Π ξ``.

        Returns
        -------
        numpy.ndarray, shape (r, r)
            ``diag(h)`` of a box (``|ξ_i| ≤ 1``), ``√D`` of an ellipsoid (``‖ξ‖ ≤ 1``).
        """
        return self.bound.root() if isinstance(self.bound, Box) else self.bound.sqrt

    def bounding_shape(self) -> np.ndarray:
        """An ellipsoid shape around the bound.

        Returns
        -------
        numpy.ndarray, shape (r, r)
            ``D`` of an ellipsoid; the trace-optimal ``(Σ h_i) diag(h_i)`` of a box.
        """
        return (self.bound.bounding_shape() if isinstance(self.bound, Box)
                else np.array(self.bound.shape))


@dataclass(frozen=True)
class Drift:
    """A value that moves by at most ``rate_i`` per step and stays in its box.

    Parameters
    ----------
    bound : Box
        ``|d_{k,i} − d̂_i| ≤ h_i`` at every step (the start anywhere in it).
    rate : array_like, shape (r,)
        ``|d_{k+1,i} − d_{k,i}| ≤ rate_i``, finite and ``>= 0``.

    Raises
    ------
    ValueError
        If ``rate`` is negative, not finite or of another length than the bound.
    """

    bound: Box
    rate: np.ndarray

    def __init__(self, bound: Box, rate: object) -> None:
        if not isinstance(bound, Box):
            raise InvalidTypeError(f"bound must be a Box, got {type(bound).__name__}",
                                   argument="bound")
        r = np.atleast_1d(as_float_array(rate, "rate"))
        if r.ndim != 1:
            raise DimensionError(f"rate must be a vector, got shape {r.shape}", argument="rate")
        check_finite(r, "rate")
        if r.size != bound.dim:
            raise DimensionError(f"rate must have {bound.dim} entries (the bound's), "
                                 f"got {r.size}", argument="rate")
        if np.any(r < 0):
            raise InvalidInputError(f"rate must be >= 0, got {r.tolist()}", argument="rate")
        object.__setattr__(self, "bound", bound)
        object.__setattr__(self, "rate", r)

    @property
    def dim(self) -> int:
        """The number of error components."""
        return self.bound.dim

    @property
    def center(self) -> np.ndarray:
        """``d̂``."""
        return self.bound.center


ErrorModel = PerStep | Constant | Drift


def as_error_models(models: object, dim: int, name: str) -> tuple[ErrorModel, ...]:
    """A checked tuple of error models whose dimensions add up to ``dim``.

    Parameters
    ----------
    models : ErrorModel or sequence of ErrorModel
        One model for the whole vector or one per consecutive block.
    dim : int
        The error vector's length (``model.nd`` or ``model.np``).
    name : str
        The argument's name for errors.

    Returns
    -------
    tuple of ErrorModel
        The blocks in order.

    Raises
    ------
    TypeError
        If an entry is not a :class:`PerStep`, :class:`Constant` or :class:`Drift`.
    ValueError
        If the dimensions do not add up to ``dim``.
    """
    items: Sequence[object] | None = (models,) if isinstance(models, (PerStep, Constant, Drift)) \
        else (models if isinstance(models, Sequence) and not isinstance(models, str) else None)
    if items is None:
        raise InvalidTypeError(f"{name} must be PerStep, Constant, Drift or a sequence of them, "
                               f"got {type(models).__name__}", argument=name)
    out = []
    for item in items:
        if not isinstance(item, (PerStep, Constant, Drift)):
            raise InvalidTypeError(f"{name} entries must be PerStep, Constant or Drift, got "
                                   f"{type(item).__name__}", argument=name)
        out.append(item)
    total = sum(m.dim for m in out)
    if total != dim:
        raise DimensionError(f"{name} must cover {dim} error components, its models cover "
                             f"{total}", argument=name)
    return tuple(out)
