"""The two estimators of :mod:`setnmpc` behind the one :class:`Estimator` interface."""

from __future__ import annotations

import numpy as np

from setnmpc import (
    BiasAugmentedEKF,
    Ellipsoid,
    EstimateLost,
    GaussianSet,
    SetOfDensitiesFilter,
    StructuredSetFilter,
)
from setnmpc.errors import InvalidTypeError
from setnmpc.systematic import Constant, ErrorModel, PerStep

from ._protocols import Estimator


class SetFilterEstimator:
    """:class:`setnmpc.SetOfDensitiesFilter` as an :class:`Estimator`.

    The filter never estimates the systematic error: it carries its bound, so
    :meth:`bias_estimate` is the bound's centre and semi-axes along the coordinates,
    and the planner predicts with the whole ``bias_set``.

    Parameters
    ----------
    filter : SetOfDensitiesFilter or StructuredSetFilter
        The filter wrapped (stepped in place).

    Raises
    ------
    TypeError
        When ``filter`` is not a :class:`setnmpc.SetOfDensitiesFilter`.
    """

    def __init__(self, filter: SetOfDensitiesFilter | StructuredSetFilter) -> None:
        if not isinstance(filter, (SetOfDensitiesFilter, StructuredSetFilter)):
            raise InvalidTypeError("filter must be a SetOfDensitiesFilter or a "
                                   "StructuredSetFilter, got "
                                   f"{type(filter).__name__}",
                                   argument='filter')
        self.filter = filter

    def predict(self, u: np.ndarray) -> GaussianSet:
        """Predict the set of densities with input ``u``.

        Parameters
        ----------
        u : numpy.ndarray, shape (nu,)
            The input applied during the step.

        Returns
        -------
        GaussianSet
            The filter's new state.
        """
        return self.filter.predict(u)

    def update(self, z: np.ndarray, measurement: str) -> GaussianSet:
        """Update the set of densities with ``z`` of ``measurement``.

        Parameters
        ----------
        z : numpy.ndarray, shape (k,)
            The measured value.
        measurement : str
            The model's measurement function that produced it.

        Returns
        -------
        GaussianSet
            The filter's new state.
        """
        return self.filter.update(z, measurement)

    @property
    def estimate(self) -> GaussianSet:
        """The current set of densities."""
        return self.filter.state

    def bias_estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """The systematic error's bound, along the coordinates.

        Returns
        -------
        center : numpy.ndarray, shape (nd,)
            The centre ``d̂`` of the bound ``E(d̂, D)`` (a copy).
        half_width : numpy.ndarray, shape (nd,)
            ``√diag D``, the bound's half-width along each coordinate.
        """
        f = self.filter
        if isinstance(f, StructuredSetFilter):
            return _structured_bias(f)
        b = f.bias_set
        return b.center.copy(), np.sqrt(np.diag(b.shape))

    def error_models(self) -> tuple[ErrorModel, ...] | None:
        """The error models a planner carries as error states, if any are not per-step.

        Returns
        -------
        tuple of ErrorModel or None
            The structured filter's ``errors`` when one of them is a
            :class:`~setnmpc.Constant` or :class:`~setnmpc.Drift`; ``None`` for the
            ellipsoidal filter and for per-step errors only.
        """
        f = self.filter
        if isinstance(f, StructuredSetFilter) and any(
                not isinstance(m, PerStep) for m in f.errors):
            return f.errors
        return None

    @property
    def augmented_state(self) -> GaussianSet:
        """The filter's set over ``x`` and its error states (:attr:`estimate` without any).

        Returns
        -------
        GaussianSet
            :attr:`setnmpc.StructuredSetFilter.augmented_state` (learned constants at
            their learned sets), or the ellipsoidal filter's state.
        """
        f = self.filter
        return f.augmented_state if isinstance(f, StructuredSetFilter) else f.state

    def planning_bias_set(self) -> Ellipsoid | None:
        """The bias set the planner should use instead of the problem's.

        Returns
        -------
        None
            Always: plan with the problem's own bias set.
        """
        return None

    @property
    def lost(self) -> EstimateLost | None:
        """The filter's :class:`setnmpc.EstimateLost` event, if its mean set left its limits."""
        return self.filter.lost


class EKFEstimator:
    """:class:`setnmpc.BiasAugmentedEKF` as an :class:`Estimator`.

    Its estimate is a one-point mean set ``E(x̂, 0)`` with the state covariance; the
    planner fixes the systematic error at its estimate ``d̂`` over the horizon.

    Parameters
    ----------
    filter : BiasAugmentedEKF
        The filter wrapped (stepped in place).

    Raises
    ------
    TypeError
        When ``filter`` is not a :class:`setnmpc.BiasAugmentedEKF`.
    """

    def __init__(self, filter: BiasAugmentedEKF) -> None:
        if not isinstance(filter, BiasAugmentedEKF):
            raise InvalidTypeError("filter must be a BiasAugmentedEKF, got "
                                   f"{type(filter).__name__}",
                                   argument='filter')
        self.filter = filter

    def predict(self, u: np.ndarray) -> GaussianSet:
        """Predict the augmented mean and covariance with input ``u``.

        Parameters
        ----------
        u : numpy.ndarray, shape (nu,)
            The input applied during the step.

        Returns
        -------
        GaussianSet
            The new :attr:`estimate`.

        Raises
        ------
        ValueError
            If the prediction is not finite (the filter keeps its previous estimate).
        """
        self.filter.predict(u)
        return self.estimate

    def update(self, z: np.ndarray, measurement: str) -> GaussianSet:
        """Update with ``z`` of ``measurement``.

        Parameters
        ----------
        z : numpy.ndarray, shape (k,)
            The measured value.
        measurement : str
            The model's measurement function that produced it.

        Returns
        -------
        GaussianSet
            The new :attr:`estimate`.

        Raises
        ------
        ValueError
            If the update is not finite (the filter keeps its previous estimate).
        """
        self.filter.update(z, measurement)
        return self.estimate

    @property
    def estimate(self) -> GaussianSet:
        """``(E(x̂, 0), P_xx)``."""
        return self.filter.as_gaussian_set()

    def bias_estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """The EKF's estimate of the systematic error.

        Returns
        -------
        center : numpy.ndarray, shape (nd,)
            The estimate ``d̂``.
        half_width : numpy.ndarray, shape (nd,)
            ``3σ`` of each component of ``d``.
        """
        return self.filter.bias_mean, 3.0 * np.sqrt(np.diag(self.filter.bias_cov))

    def planning_bias_set(self) -> Ellipsoid:
        """The bias set the planner uses: the systematic error fixed at its estimate.

        Returns
        -------
        Ellipsoid
            The point ``E(d̂, 0)``.
        """
        return Ellipsoid.point(self.filter.bias_mean)

    @property
    def lost(self) -> None:
        """The EKF has no validity limits."""
        return None


def as_estimator(obj: object) -> Estimator:
    """``obj`` as an :class:`Estimator`: the two setnmpc filters are wrapped, others kept.

    Parameters
    ----------
    obj : SetOfDensitiesFilter, BiasAugmentedEKF or Estimator
        A setnmpc filter, or an object that already has the Estimator methods.

    Returns
    -------
    Estimator
        A :class:`SetFilterEstimator` or :class:`EKFEstimator` around a setnmpc
        filter; any other estimator itself.

    Raises
    ------
    TypeError
        When ``obj`` is neither a setnmpc filter nor has the Estimator methods.
    """
    if isinstance(obj, (SetOfDensitiesFilter, StructuredSetFilter)):
        return SetFilterEstimator(obj)
    if isinstance(obj, BiasAugmentedEKF):
        return EKFEstimator(obj)
    if isinstance(obj, Estimator):
        return obj
    raise InvalidTypeError(f"{type(obj).__name__} is not an Estimator (predict, update, estimate, "
                           "bias_estimate)")


def _structured_bias(f: StructuredSetFilter) -> tuple[np.ndarray, np.ndarray]:
    """The current set of ``d`` per block: a per-step block's bound, a constant's set
    (learned when it is learned, :meth:`setnmpc.StructuredSetFilter.constant_set`), a
    drift's rows of the augmented mean set; centre and half-width per coordinate."""
    center, half = [], []
    constants = iter(range(len(f.layout.constants)))
    drifts = iter(f.layout.drifts)
    mean_set = None
    for m in f.errors:
        if isinstance(m, PerStep):
            center.append(m.bound.center)
            half.append(np.sqrt(np.diag(m.bound.shape)))
            continue
        if isinstance(m, Constant):
            part = f.constant_set(next(constants))
        else:
            rows, _, _ = next(drifts)
            mean_set = f.augmented_state.mean_set if mean_set is None else mean_set
            part = mean_set._project(rows)  # type: ignore[attr-defined]
        center.append(part.center)
        half.append(part.half_widths())
    return np.concatenate(center), np.concatenate(half)
