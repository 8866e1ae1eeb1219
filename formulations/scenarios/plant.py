"""The true system of a closed-loop experiment: a simulated plant and its sensors.

:class:`SimulatedPlant` implements the ``Plant`` protocol of
:mod:`solvers.experiments` (structurally; this module imports nothing from
``solvers``). Everything random in a run — the true start state, the systematic
error profile, the process and measurement noise — is drawn once from the run's
seed in :meth:`SimulatedPlant.reset`, so every controller of one seed sees the
same disturbances and the comparison is paired.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import block_diag

from setnmpc import (
    BiasAugmentedEKF,
    Ellipsoid,
    GaussianSet,
    Model,
    SetOfDensitiesFilter,
    StructuredSetFilter,
)
from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError
from setnmpc.validation import as_float_array, as_int, as_psd

# FigureStyle lives in .figure; kept importable from here for walking_robot's import
from .figure import FigureStyle as FigureStyle
from .preset import check_options


@dataclass(frozen=True)
class Sensor:
    """A measurement of the model taken on a schedule: every ``period``-th step.

    Attributes
    ----------
    name : str
        The model's measurement function ``h`` (``Model(..., measurements={name: h})``).
    period : int
        Measured at times ``k = period, 2·period, …`` (after the step into ``k``).
    noise_cov : ndarray
        ``R`` of the additive Gaussian noise ``v``.

    Raises
    ------
    ValueError
        If ``name`` is empty, ``period`` is not an integer ``>= 1`` or ``noise_cov``
        is not symmetric positive semi-definite.
    """

    name: str
    period: int
    noise_cov: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InvalidInputError(f"a sensor name must be a non-empty string, got {self.name!r}",
                                    argument="name")
        if (not isinstance(self.period, (int, np.integer)) or isinstance(self.period, bool)
                or self.period < 1):
            raise InvalidInputError(f"sensor {self.name!r}: period must be an integer >= 1, "
                                    f"got {self.period!r}", argument="period")
        try:
            cov = as_psd(np.atleast_2d(as_float_array(self.noise_cov, "noise_cov")), "noise_cov")
        except InvalidInputError as err:  # the same error, saying which sensor
            raise type(err)(f"sensor {self.name!r}: {err}", argument="noise_cov") from None
        object.__setattr__(self, "noise_cov", cov)

    @property
    def dim(self) -> int:
        """Number of measured values."""
        return len(self.noise_cov)

    def measured_at(self, time: int) -> bool:
        """Whether the sensor measures at time ``time``.

        Parameters
        ----------
        time : int
            The time step, counted from the start state at ``0``.

        Returns
        -------
        bool
            ``True`` when ``time >= 1`` is a multiple of ``period``.
        """
        return time >= 1 and time % self.period == 0


def planar_pose_set(start: object, bound: float, sigma_position: float,
                    sigma_heading: float) -> GaussianSet:
    """``(E(start, diag(b², b², 0)), diag(σ_p², σ_p², σ_θ²))`` for a pose ``(x, y, θ)``.

    The mean set is a disc of radius ``bound`` in the position; the heading has no
    set-valued uncertainty at the start.
    """
    return GaussianSet(Ellipsoid(start, np.diag([bound**2, bound**2, 0.0])),
                       np.diag([sigma_position**2] * 2 + [sigma_heading**2]))


class SimulatedPlant:
    """True dynamics ``x⁺ = a(x, u, w, d)`` with Gaussian noise and a jumping systematic error.

    ``w_k ~ N(0, C_w)``; the systematic error ``d_k`` is piecewise constant, each
    piece lasting a uniform number of steps in ``bias_jump`` and taking a value
    uniformly distributed in ``bias_set``; the sensors add ``v ~ N(0, R)``.

    Parameters
    ----------
    model : Model
        The true dynamics and measurement functions.
    initial_set : GaussianSet
        The true start state is a draw from it.
    noise_cov : array_like, shape (nw, nw)
        ``C_w``.
    bias_set : Ellipsoid
        Where the systematic error lies.
    sensors : sequence of Sensor
        What is measured and when.
    bias_jump : (int, int)
        Fewest and most steps between two jumps of the systematic error.
    fixed_bias : array_like, shape (nd,), optional
        A constant systematic error for the whole run instead of the jumping profile
        (e.g. the end of the bound that turns the robot towards the wall); it must
        lie in ``bias_set``.

    Notes
    -----
    The draws, in this order from ``numpy.random.default_rng(seed)``: the start
    state (``initial_set.sample``); per piece of the bias profile its length
    ``integers(lo, hi + 1)`` and its value (``d̂ + uniform(−√D, √D)`` for a scalar
    error, ``bias_set.sample`` otherwise); the process noise ``(steps, nw)``; the
    stacked noise of all sensors ``(steps, Σ nz)`` (drawn only when there is a sensor).
    With ``fixed_bias`` the profile's draws are made all the same (and discarded),
    so the noise of a seed is the same as with the jumping profile: runs of the two
    are paired.

    Raises
    ------
    TypeError
        If ``model``, ``initial_set`` or ``bias_set`` is not of its type, or
        ``sensors`` holds anything but :class:`Sensor` objects.
    ValueError
        If ``bias_jump`` is not two integers ``1 <= lo <= hi``, ``noise_cov`` is not
        PSD of size ``nw``, ``fixed_bias`` has the wrong length, is not finite
        or lies outside ``bias_set``, or ``initial_set``/``bias_set`` does not have
        the model's ``nx``/``nd`` (a :class:`~setnmpc.DimensionError` naming it).
    """

    def __init__(self, model: Model, initial_set: GaussianSet, noise_cov: object,
                 bias_set: Ellipsoid, sensors: Sequence[Sensor] = (),
                 bias_jump: tuple[int, int] = (40, 120), fixed_bias: object = None) -> None:
        if not isinstance(model, Model):
            raise InvalidTypeError(f"model must be a setnmpc.Model, got {type(model).__name__}",
                                   argument='model')
        if not isinstance(initial_set, GaussianSet):
            raise InvalidTypeError("initial_set must be a GaussianSet, got "
                                   f"{type(initial_set).__name__}",
                                   argument='initial_set')
        if not isinstance(bias_set, Ellipsoid):
            raise InvalidTypeError(f"bias_set must be an Ellipsoid, got {type(bias_set).__name__}",
                                   argument='bias_set')
        if initial_set.dim != model.nx:
            raise DimensionError(f"initial_set must have dimension {model.nx} (model.nx), "
                                 f"got {initial_set.dim}", argument="initial_set")
        if bias_set.dim != model.nd:
            raise DimensionError(f"bias_set must have dimension {model.nd} (model.nd), "
                                 f"got {bias_set.dim}", argument="bias_set")
        if isinstance(bias_jump, (str, bytes)) or not hasattr(bias_jump, "__len__") or len(
                bias_jump) != 2:
            raise InvalidInputError(f"bias_jump must be two integers 1 <= lo <= hi, got "
                                    f"{bias_jump!r}", argument='bias_jump')
        if isinstance(sensors, (str, bytes)) or not all(isinstance(s, Sensor) for s in sensors):
            raise InvalidTypeError(f"sensors must be a sequence of Sensor, got {sensors!r}",
                                   argument="sensors")
        lo, hi = bias_jump
        if not (isinstance(lo, (int, np.integer)) and isinstance(hi, (int, np.integer))
                and 1 <= lo <= hi):
            raise InvalidInputError(f"bias_jump must be integers 1 <= lo <= hi, got {bias_jump!r}",
                                    argument='bias_jump')
        self.model = model
        self.initial_set = initial_set
        self.noise_cov = as_psd(noise_cov, "noise_cov", model.nw)
        self.bias_set = bias_set
        self.sensors = tuple(sensors)
        self.bias_jump = (int(lo), int(hi))
        self.fixed_bias: np.ndarray | None = None
        if fixed_bias is not None:
            value = np.atleast_1d(as_float_array(fixed_bias, "fixed_bias"))
            if value.shape != (model.nd,) or not np.all(np.isfinite(value)):
                raise InvalidInputError(f"fixed_bias must be a finite vector of length {model.nd}, "
                                        f"got {fixed_bias!r}", argument='fixed_bias')
            if not bias_set.contains(value, tol=1e-9):
                raise InvalidInputError(f"fixed_bias {value.tolist()} lies outside bias_set",
                                        argument='fixed_bias')
            self.fixed_bias = value
        self._x = np.asarray(initial_set.center, dtype=float).copy()
        self._bias = np.zeros((0, model.nd))
        self._w = np.zeros((0, model.nw))
        self._v = np.zeros((0, 0))

    @property
    def dims(self) -> dict[str, int]:
        """``nx``, ``nu``, ``nw``, ``nd`` of the true dynamics and the initial set's ``dim``."""
        m = self.model
        return {"nx": m.nx, "nu": m.nu, "nw": m.nw, "nd": m.nd,
                "initial_set": self.initial_set.dim, "bias_set": self.bias_set.dim}

    def reset(self, seed: int, steps: int) -> np.ndarray:
        """Draw every disturbance of a run of ``steps`` steps from ``seed``.

        The draws and their order are those of the class's Notes; the plant's
        state becomes the drawn start state.

        Parameters
        ----------
        seed : int
            Seed of ``numpy.random.default_rng``.
        steps : int
            Number of steps the run will take (the disturbances drawn cover
            steps ``0..steps − 1``).

        Returns
        -------
        numpy.ndarray, shape (nx,)
            The true start state ``x_0`` (a copy).
        """
        rng = np.random.default_rng(seed)
        self._x = self.initial_set.sample(1, rng)[0]
        nd = self.model.nd
        bias = np.empty((steps, nd))
        lo, hi = self.bias_jump
        center = self.bias_set.center
        k = 0
        while k < steps:
            length = int(rng.integers(lo, hi + 1))
            if nd == 1:
                bound = float(np.sqrt(self.bias_set.shape[0, 0]))
                bias[k:k + length] = center[0] + rng.uniform(-bound, bound)
            else:
                bias[k:k + length] = self.bias_set.sample(1, rng)[0]
            k += length
        self._bias = bias if self.fixed_bias is None else np.tile(self.fixed_bias, (steps, 1))
        self._w = rng.multivariate_normal(np.zeros(self.model.nw), self.noise_cov, size=steps)
        if self.sensors:
            r = block_diag(*(s.noise_cov for s in self.sensors))
            self._v = rng.multivariate_normal(np.zeros(len(r)), r, size=steps)
        return self._x.copy()

    @property
    def state(self) -> np.ndarray:
        """The current true state."""
        return self._x.copy()

    def bias(self, step: int) -> np.ndarray:
        """The true systematic error ``d_step`` acting during step ``step``.

        Parameters
        ----------
        step : int
            The step, ``0..steps − 1`` of the last :meth:`reset`.

        Returns
        -------
        numpy.ndarray, shape (nd,)
            ``d_step`` (a copy).

        Raises
        ------
        InvalidInputError
            If ``step`` is not an integer step of the last :meth:`reset` (an
            :class:`~setnmpc.InvalidTypeError` for a non-integer).
        """
        return self._bias[self._step_index(step)].copy()

    def _step_index(self, step: object) -> int:
        """``step`` checked against the steps drawn by the last :meth:`reset`."""
        if not len(self._w):
            raise InvalidInputError("the plant has no drawn steps: call reset(seed, steps) "
                                    "first", argument="step")
        return as_int(step, "step", minimum=0, maximum=len(self._w) - 1)

    def step(self, step: int, u: ArrayLike) -> np.ndarray:
        """Apply ``u`` during step ``step``: ``x ← a(x, u, w_step, d_step)``.

        Parameters
        ----------
        step : int
            The step, ``0..steps − 1`` of the last :meth:`reset`; selects the drawn
            noise ``w_step`` and systematic error ``d_step``.
        u : array_like, shape (nu,)
            The input.

        Returns
        -------
        numpy.ndarray, shape (nx,)
            The new true state (a copy).

        Raises
        ------
        InvalidInputError
            For a ``step`` as :meth:`bias` refuses, or a ``u`` the model refuses.
        """
        step = self._step_index(step)
        self._x = self.model.step(self._x, u, self._w[step], self._bias[step])
        return self._x.copy()

    def measurements(self, step: int) -> dict[str, np.ndarray]:
        """The values measured after step ``step`` (at time ``step + 1``).

        Parameters
        ----------
        step : int
            The step just taken, ``0..steps − 1`` of the last :meth:`reset`.

        Returns
        -------
        dict of str to numpy.ndarray
            ``h_name(x) + v`` of the current true state for every sensor that
            measures at time ``step + 1``, keyed by sensor name (empty when none does).

        Raises
        ------
        InvalidInputError
            For a ``step`` as :meth:`bias` refuses.
        """
        step = self._step_index(step)
        out = {}
        start = 0
        for sensor in self.sensors:
            if sensor.measured_at(step + 1):
                noise = self._v[step, start:start + sensor.dim]
                out[sensor.name] = self.model.measure(self._x, sensor.name) + noise
            start += sensor.dim
        return out


class RangeSensingExperiment:
    """Experiment pieces shared by scenarios with one scheduled sensor (``sensor_name``).

    A mixin for a scenario that has ``model``, ``initial_set``, ``noise_cov``,
    ``bias_set``, ``measurement_noise_cov``, ``measurement_period`` and
    ``ekf_bias_sigma``; it adds the sensor schedule, the plant and the two filters
    the built-in controllers use.
    """

    sensor_name: str = "ranges"
    """The model's measurement function the sensor reads."""

    model: Model
    initial_set: GaussianSet
    noise_cov: np.ndarray
    bias_set: Ellipsoid
    measurement_noise_cov: np.ndarray

    @property
    @abstractmethod
    def measurement_period(self) -> int:
        """The sensor measures every this many steps (each scenario defines it)."""

    @property
    @abstractmethod
    def ekf_bias_sigma(self) -> float:
        """σ_b of the EKF's bias random walk per step (each scenario defines it)."""

    @property
    def sensors(self) -> tuple[Sensor, ...]:
        """The sensor, every ``measurement_period``-th step."""
        return (Sensor(self.sensor_name, self.measurement_period, self.measurement_noise_cov),)

    @property
    def plant_fixed_bias(self) -> np.ndarray | None:
        """A constant true systematic error instead of the jumping one (``None``: jumping)."""
        return None

    @property
    def measurement_bias_shape(self) -> np.ndarray | None:
        """``R_s`` of a bounded measurement bias ``e ∈ E(0, R_s)`` (``None``: none)."""
        return None

    @property
    def ekf_measurement_noise_cov(self) -> np.ndarray:
        """The ``R`` the EKF baselines use (default: the sensor's own)."""
        return self.measurement_noise_cov

    def bias_jump(self, settings: object = None) -> tuple[int, int]:
        """Fewest and most steps between two jumps of the plant's systematic error.

        Parameters
        ----------
        settings : object, optional
            Anything with ``bias_jump_min`` and ``bias_jump_max`` attributes, as
            :class:`solvers.experiments.ClosedLoopSettings` carries them; a missing
            attribute (or ``None``) gives its default.

        Returns
        -------
        tuple of int
            ``(bias_jump_min, bias_jump_max)``, by default ``(40, 120)``.
        """
        return (getattr(settings, "bias_jump_min", 40), getattr(settings, "bias_jump_max", 120))

    def plant(self, settings: object = None) -> SimulatedPlant:
        """The true system: the model with its noise and a bias that jumps in its bound.

        The bias stays at :attr:`plant_fixed_bias` instead when that is not ``None``.

        Parameters
        ----------
        settings : object, optional
            Where ``bias_jump()`` reads the jump interval from.

        Returns
        -------
        SimulatedPlant
            A new plant with :attr:`sensors`.
        """
        return SimulatedPlant(self.model, self.initial_set, self.noise_cov, self.bias_set,
                              self.sensors, bias_jump=self.bias_jump(settings),
                              fixed_bias=self.plant_fixed_bias)

    def set_filter(self, **options: Any) -> SetOfDensitiesFilter | StructuredSetFilter:
        """The set-of-densities filter started at ``initial_set``.

        Parameters
        ----------
        **options
            Keyword arguments of :class:`setnmpc.SetOfDensitiesFilter` (``gain``,
            ``lam``, ``inflate``, ...). A :attr:`measurement_bias_shape` is passed as
            its ``measurement_bias`` unless ``options`` gives one.

        Returns
        -------
        SetOfDensitiesFilter
            The filter with the scenario's model, noise, bias set and sensor.

        Raises
        ------
        TypeError
            For an option the filter does not take, or one this method sets (an
            :class:`~setnmpc.InvalidTypeError` naming it).
        """
        check_options(options, SetOfDensitiesFilter, "set filter",
                      taken=("model", "initial_set", "noise_cov", "bias_set", "measurement_noise"))
        bias = self.measurement_bias_shape
        if bias is not None:
            options.setdefault("measurement_bias", {self.sensor_name: bias})
        return SetOfDensitiesFilter(self.model, self.initial_set, self.noise_cov, self.bias_set,
                                    {self.sensor_name: self.measurement_noise_cov}, **options)

    def parameter_ekf(self, model: Model, parameter_variance: float) -> BiasAugmentedEKF:
        """The EKF of :meth:`bias_ekf` with the model's constant parameters ``p`` as states.

        The baseline a navigation engineer builds when told a measurement error is a
        constant (a landmark's survey offset): the state ``(x, d, p)``, ``p`` with zero
        process noise and prior ``N(0, σ_p² I)``, the sensor's own ``R`` (the error no
        longer added to it).

        Parameters
        ----------
        model : Model
            The scenario's model with the parameters ``p`` in its measurements.
        parameter_variance : float
            ``σ_p²``, the prior variance of each parameter.

        Returns
        -------
        BiasAugmentedEKF
            A new filter at that prior.
        """
        init = self.initial_set
        n_par = model.n_parameters
        return BiasAugmentedEKF(
            model, init.center, init.cov + 0.25 * init.mean_set.shape, self.noise_cov,
            self.bias_set.center, self.bias_set.shape / 3.0, self.ekf_bias_sigma,
            {self.sensor_name: self.measurement_noise_cov},
            parameter_mean=np.zeros(n_par),
            parameter_cov=float(parameter_variance) * np.eye(n_par))

    def bias_ekf(self) -> BiasAugmentedEKF:
        """The paper's baseline: an EKF on ``(x, d)`` with a random-walk bias.

        Prior: mean the centre of ``initial_set``; state covariance ``C₀ + X₀/4``
        (``X₀/4`` is the covariance of a uniform distribution on a disc of means);
        bias ``N(d̂, D/3)``, the variance of a uniform scalar bias in its bound;
        random walk σ_b = ``ekf_bias_sigma`` per step; measurement noise
        :attr:`ekf_measurement_noise_cov`.

        Returns
        -------
        BiasAugmentedEKF
            A new filter at that prior.
        """
        return BiasAugmentedEKF(
            self.model, self.initial_set.center,
            self.initial_set.cov + 0.25 * self.initial_set.mean_set.shape, self.noise_cov,
            self.bias_set.center, self.bias_set.shape / 3.0, self.ekf_bias_sigma,
            {self.sensor_name: self.ekf_measurement_noise_cov})
