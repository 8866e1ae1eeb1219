"""State estimators: the set-of-densities filter and the bias-augmented EKF baseline.

:class:`SetOfDensitiesFilter` keeps a :class:`GaussianSet` and alternates the
nonlinear prediction (:func:`setnmpc.predict`) with measurement updates
(:func:`setnmpc.update`). :class:`BiasAugmentedEKF` is the paper's baseline:
an EKF whose state is augmented by the systematic error ``d``, modelled as a slowly
varying random walk ``d⁺ = d + w_b``, ``w_b ~ N(0, diag(σ_b²))``.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TypedDict, cast

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import block_diag

from .densities import GaussianSet
from .ellipsoid import Ellipsoid
from .errors import DimensionError, InvalidInputError, InvalidTypeError
from .linearization import check_fit_options, check_model
from .model import Model
from .prediction import _predict_batch
from .update import Gain, gain_matrix, joseph, measurement_names, update
from .validation import as_bool, as_choice, as_psd, as_real, as_vector


def _noise_by_name(model: Model, measurement_noise: object) -> dict[str, np.ndarray]:
    """``R`` per measurement name; a single matrix serves a one-sensor model."""
    if isinstance(measurement_noise, Mapping):
        noise = dict(measurement_noise)
    else:
        if len(model.measurement_names) != 1:
            raise InvalidTypeError("measurement_noise must be a mapping from measurement name to R "
                                   "for a model with several measurements",
                                   argument='measurement_noise')
        noise = {model.measurement_names[0]: measurement_noise}
    out = {}
    for name, value in noise.items():
        measurement_names(model, name)
        out[name] = as_psd(value, f"measurement_noise[{name!r}]", model.measurement_dim(name))
    return out


def _stacked_noise(noise: dict[str, np.ndarray], names: list[str]) -> np.ndarray:
    missing = [name for name in names if name not in noise]
    if missing:
        raise InvalidInputError(f"no measurement_noise given for {missing}")
    return block_diag(*(noise[name] for name in names))


class EstimateLostWarning(RuntimeWarning):
    """Issued once when a :class:`SetOfDensitiesFilter` records :class:`EstimateLost`."""


@dataclass(frozen=True)
class EstimateLost:
    """The mean set left the region where its linearization means anything.

    Recorded by :class:`SetOfDensitiesFilter` when the half-width of the region the
    true state can be in — the mean set ⊕ the κσ ellipsoid of the covariance —
    along a state coordinate exceeds its limit (``validity_limits``). The fits of
    prediction and update serve that whole region (the covariance is propagated
    through the same fitted matrices); beyond the limit they span so much of the
    nonlinearity that the set, though still an enclosure, no longer tells the
    planner anything useful.
    """

    step: int
    """Number of predictions the filter had made when the limit was exceeded."""
    component: int
    """The state coordinate whose half-width exceeded its limit."""
    half_width: float
    """``√X_ii + κ √C_ii`` at that moment."""
    limit: float
    """The limit it exceeded."""


def _validity_limits(limits: object, n: int) -> np.ndarray:
    """Per-coordinate limits of the mean set's half-width (``inf``: none)."""
    out = np.full(n, np.inf)
    if limits is None:
        return out
    if not isinstance(limits, Mapping):
        raise InvalidTypeError("validity_limits must be a mapping from state index to the largest "
                               f"half-width, got {type(limits).__name__}",
                               argument='validity_limits')
    for index, value in limits.items():
        if (not isinstance(index, (int, np.integer)) or isinstance(index, bool)
                or not 0 <= index < n):
            raise InvalidInputError(f"validity_limits keys must be state indices in 0..{n - 1}, "
                                    f"got {index!r}", argument='validity_limits')
        is_number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
            value, (bool, np.bool_))
        if not is_number:
            raise InvalidTypeError(f"validity_limits[{index}] must be a number > 0, got {value!r}",
                                   argument='validity_limits')
        limit = float(value)
        if not limit > 0.0:
            raise InvalidInputError(f"validity_limits[{index}] must be > 0, got {value!r}",
                                    argument='validity_limits')
        out[int(index)] = limit
    return out


class _FitOptions(TypedDict):
    points_per_axis: int
    jacobian_weight: float
    inflate: bool


def validity_loss(half: np.ndarray, limits: np.ndarray, step: int, label: str
                  ) -> EstimateLost | None:
    """The :class:`EstimateLost` event of the first state whose half-width exceeds its limit.

    ``half_i = h_i + κ σ_i`` (the mean set's half-width plus ``κ`` standard deviations)
    against ``limits_i``; warns with :class:`EstimateLostWarning` when one is over,
    ``None`` when none is. Shared by the ellipsoidal and the structured filter.
    """
    over = np.flatnonzero(half > limits)
    if not over.size:
        return None
    i = int(over[0])
    warnings.warn(f"{label} estimate lost at step {step}: half-width {half[i]:.3g} of state "
                  f"{i} exceeds its validity limit {limits[i]:.3g}", EstimateLostWarning,
                  stacklevel=4)
    return EstimateLost(step, i, float(half[i]), float(limits[i]))


class SetOfDensitiesFilter:
    """Recursive estimator whose state is a set of densities ``(E(c, X), C)``.

    Parameters
    ----------
    model : Model
        Dynamics ``a(x, u, w, d)`` and measurements ``h(x)``.
    initial_set : GaussianSet
        The prior ``(E(c₀, X₀), C₀)``.
    noise_cov : array_like, shape (nw, nw)
        Covariance of the process noise ``w``.
    bias_set : Ellipsoid
        The bound ``E(d̂, D)`` of the systematic error.
    measurement_noise : array_like or mapping
        ``R`` per measurement name (one matrix for a one-sensor model).
    measurement_bias : mapping, optional
        ``R_s`` per measurement name, a bounded measurement bias ``e ∈ E(0, R_s)``.
    gain : {"kalman", "combined"}
        The update gain (see :func:`setnmpc.update_batch`).
    lam : float
        ``λ`` of the combined gain.
    points_per_axis, jacobian_weight : int, float
        Options of the fits in prediction and update.
    inflate : bool
        Add the bounded linearization errors of prediction and update to the mean
        set (default on, ``setnmpc.remainder``): the set then stays an enclosure
        over whole runs.
    validity_limits : mapping of int to float, optional
        Largest meaningful half-width ``√X_ii + κ √C_ii`` of the mean set ⊕ κσ per
        state index (e.g. ``{2: radians(30)}`` for a heading). When one is exceeded
        the filter records an :class:`EstimateLost` event (``lost``) and warns
        once.
    validity_kappa : float
        ``κ`` of the validity check (default 3).

    Raises
    ------
    TypeError
        If ``model`` is not a :class:`Model`, ``initial_set`` not a
        :class:`GaussianSet`, ``bias_set`` not an :class:`Ellipsoid`,
        ``validity_limits`` not a mapping, ``points_per_axis`` not an integer,
        ``jacobian_weight``, ``lam`` or ``validity_kappa`` not a number,
        ``inflate`` not a bool, a covariance not an array of numbers, a
        key of ``measurement_noise`` or ``measurement_bias`` not a str, or
        ``measurement_noise`` a single matrix for a model with several measurements.
    ValueError
        If ``initial_set`` does not have dimension ``model.nx`` or ``bias_set``
        not ``model.nd``; a covariance is
        not symmetric PSD, of the wrong size or not finite; a measurement name is
        unknown; ``points_per_axis < 1`` or ``jacobian_weight < 0``; a key of
        ``validity_limits`` is not a state index or a limit not ``> 0``; ``gain``
        is not ``"kalman"`` or ``"combined"``; or ``lam`` or ``validity_kappa`` is
        not finite and ``>= 0``.

    Warns
    -----
    EstimateLostWarning
        Once, when the initial set (or a later one, see :meth:`predict` and
        :meth:`update`) exceeds a validity limit.

    Notes
    -----
    The default gain is the combined one: on the walking robot the Kalman gain,
    which ignores ``X``, left a mean set five times wider while the landmarks were
    in view, and with the inflation that keeps it an enclosure the set diverged
    once they were behind (``docs/filter_stability.md``).
    """

    def __init__(self, model: Model, initial_set: GaussianSet, noise_cov: object,
                 bias_set: Ellipsoid, measurement_noise: object, *,
                 measurement_bias: Mapping[str, object] | None = None,
                 gain: Gain = "combined", lam: float = 1.0, points_per_axis: int = 1,
                 jacobian_weight: float = 1.0, inflate: bool = True,
                 validity_limits: Mapping[int, float] | None = None,
                 validity_kappa: float = 3.0) -> None:
        self.model = check_model(model)
        if not isinstance(initial_set, GaussianSet):
            raise InvalidTypeError("initial_set must be a GaussianSet, got "
                                   f"{type(initial_set).__name__}",
                                   argument='initial_set')
        self._state = initial_set
        if self._state.dim != model.nx:
            raise InvalidInputError(f"initial_set must have dimension {model.nx}, "
                                    f"got {self._state.dim}", argument='initial_set')
        self.noise_cov = as_psd(noise_cov, "noise_cov", model.nw)
        if not isinstance(bias_set, Ellipsoid):
            raise InvalidTypeError(f"bias_set must be an Ellipsoid, got {type(bias_set).__name__}",
                                   argument='bias_set')
        if bias_set.dim != model.nd:
            raise DimensionError(f"bias_set must have dimension {model.nd} (model.nd), "
                                 f"got {bias_set.dim}", argument="bias_set")
        self.bias_set = bias_set
        self._noise = _noise_by_name(model, measurement_noise)
        if measurement_bias is not None and not isinstance(measurement_bias, Mapping):
            raise InvalidTypeError("measurement_bias must be a mapping from measurement name to "
                                   f"its bound's shape, got {type(measurement_bias).__name__}",
                                   argument="measurement_bias")
        self._bias = ({} if measurement_bias is None
                      else _noise_by_name(model, dict(measurement_bias)))
        self.gain: Gain = cast(Gain, as_choice(gain, "gain", ("kalman", "combined")))
        self.lam = as_real(lam, "lam", minimum=0.0)
        # checked here, where given, not at the first prediction
        m, weight = check_fit_options(points_per_axis, jacobian_weight)
        self.fit_options: _FitOptions = {"points_per_axis": m,
                                         "jacobian_weight": weight,
                                         "inflate": as_bool(inflate, "inflate")}
        self.last_residual = 0.0
        self.validity_limits = _validity_limits(validity_limits, model.nx)
        self.validity_kappa = as_real(validity_kappa, "validity_kappa", minimum=0.0)
        self.steps = 0
        self.lost: EstimateLost | None = None
        self._check_validity()

    @property
    def state(self) -> GaussianSet:
        """The current set of densities."""
        return self._state

    def _check_validity(self) -> None:
        if self.lost is not None:
            return
        half = (np.sqrt(np.clip(np.diagonal(self._state.mean_set.shape), 0.0, None))
                + self.validity_kappa * np.sqrt(np.clip(np.diagonal(self._state.cov), 0.0, None)))
        self.lost = validity_loss(half, self.validity_limits, self.steps, "set-of-densities")

    def predict(self, u: ArrayLike) -> GaussianSet:
        """Predict through the dynamics with input ``u``; returns the new state.

        One step of :func:`setnmpc.predict_batch` with the filter's noise, bias set
        and fit options; ``last_residual`` takes the fit's residual,
        ``steps`` counts the prediction and the validity limits are checked.

        Parameters
        ----------
        u : array_like, shape (nu,)
            The input applied during the step.

        Returns
        -------
        GaussianSet
            The predicted set of densities ``(E(c⁺, X⁺), C⁺)``, now :attr:`state`.

        Raises
        ------
        TypeError
            If ``u`` is not an array of numbers.
        ValueError
            If ``u`` does not have length ``model.nu`` or holds NaN/inf, or the
            predicted set is not finite or not PSD; the state is then left as it was.

        Warns
        -----
        EstimateLostWarning
            When the predicted set is the first to exceed a validity limit.
        """
        s = self._state
        # the state is the filter's own (checked when computed); only u is new
        opts = self.fit_options
        out = _predict_batch(s.center[None], s.mean_set.shape[None], s.cov[None],
                             as_vector(u, "u", self.model.nu)[None], self.model,
                             self.noise_cov, self.bias_set, opts["points_per_axis"],
                             float(opts["jacobian_weight"]), opts["inflate"])
        self._state = out.state_set(0)
        self.last_residual = float(out.residuals[0])
        self.steps += 1
        self._check_validity()
        return self._state

    def update(self, z: ArrayLike, measurement: str | Sequence[str] | None = None) -> GaussianSet:
        """Update with the measured value(s) ``z`` of ``measurement`` (names stacked).

        :func:`setnmpc.update` with the filter's gain and fit options, the
        noise ``R`` of the named measurements stacked block-diagonally (their
        ``measurement_bias`` likewise, zero for sensors without one).

        Parameters
        ----------
        z : array_like, shape (k,)
            The measured values, the named measurements' components stacked in the
            order of ``measurement`` (``k`` their total length).
        measurement : str or sequence of str, optional
            The measurement name(s); ``None`` (default) for the model's only one.

        Returns
        -------
        GaussianSet
            The updated set of densities, now :attr:`state`.

        Raises
        ------
        TypeError
            If ``z`` is not an array of numbers or a measurement name not a str.
        ValueError
            If ``measurement`` is omitted for a model with several measurements,
            names an unknown measurement or one given no ``measurement_noise``;
            ``z`` has the wrong length or holds NaN/inf; the innovation covariance
            is singular; or the updated set is not finite or not PSD. The state is
            then left as it was.

        Warns
        -----
        EstimateLostWarning
            When the updated set is the first to exceed a validity limit.
        """
        names = measurement_names(self.model, measurement)
        r_bias = None
        if any(name in self._bias for name in names):
            zero = {name: np.zeros_like(r) for name, r in self._noise.items()}
            r_bias = _stacked_noise({**zero, **self._bias}, names)
        self._state = update(self._state, self.model, z, names,
                             _stacked_noise(self._noise, names), measurement_bias=r_bias,
                             gain=self.gain, lam=self.lam, **self.fit_options)
        self._check_validity()
        return self._state


class BiasAugmentedEKF:
    """EKF on the augmented state ``(x, d)`` with a random-walk systematic error.

    Parameters
    ----------
    model : Model
        Dynamics ``a(x, u, w, d)`` and measurements ``h(x)``.
    initial_mean : array_like, shape (n,)
    initial_cov : array_like, shape (n, n)
        Prior of the state ``x``.
    noise_cov : array_like, shape (nw, nw)
        Covariance of the process noise ``w``.
    bias_mean : array_like, shape (nd,)
    bias_cov : array_like, shape (nd, nd)
        Prior of the systematic error ``d`` (e.g. ``d_max²/3`` for a uniform bound).
    bias_random_walk : float or array_like, shape (nd,)
        ``σ_b``, the standard deviation of the per-step random walk of ``d``.
    measurement_noise : array_like or mapping
        ``R`` per measurement name (one matrix for a one-sensor model).
    parameter_mean : array_like, shape (n_parameters,), optional
    parameter_cov : array_like, shape (n_parameters, n_parameters), optional
        Prior of the model's constant measurement parameters ``p`` (a model built
        with ``Model(p=...)``, e.g. landmark offsets): they become states with zero
        process noise, ``p⁺ = p``, estimated from the measurements ``h(x, p)`` —
        the augmented filter a navigation engineer builds for a constant survey
        error (prior ``N(0, b²/3 I)`` for offsets bounded by ``b``). Default: mean
        0 and covariance 0, ``p`` known to be 0. Only for a model with parameters.

    Raises
    ------
    TypeError
        If ``model`` is not a :class:`Model`, an array argument is not an array of
        numbers, a key of ``measurement_noise`` is not a str, or
        ``measurement_noise`` is a single matrix for a model with several
        measurements.
    ValueError
        If a mean or covariance has the wrong size, is not finite or (a
        covariance) not symmetric PSD; ``bias_random_walk`` is not one or ``nd``
        values ``>= 0``; a measurement name is unknown; or a parameter prior is
        given for a model without parameters.

    Notes
    -----
    The state is ``(x, d, p)`` (``p`` empty for a model without parameters).
    Prediction, with ``F = [[∂a/∂x, ∂a/∂d, 0], [0, I, 0], [0, 0, I]]`` at the mean
    ``(x̂, d̂)``:

        x̂⁺ = a(x̂, u, 0, d̂),  d̂⁺ = d̂,  p̂⁺ = p̂,
        P⁺ = F P Fᵀ + blkdiag(B_w C_w B_wᵀ, diag(σ_b²), 0).

    Update with ``H = [∂h/∂x, 0, ∂h/∂p]`` at ``(x̂, p̂)``, ``K = P Hᵀ (H P Hᵀ + R)⁻¹``:
    ``(x̂, d̂, p̂) += K (z − h(x̂, p̂))`` and the Joseph form for ``P``.
    """

    def __init__(self, model: Model, initial_mean: object, initial_cov: object,
                 noise_cov: object, bias_mean: object, bias_cov: object,
                 bias_random_walk: object, measurement_noise: object,
                 parameter_mean: object = None, parameter_cov: object = None) -> None:
        self.model = check_model(model)
        n, nd, n_par = model.nx, model.nd, model.n_parameters
        if n_par == 0 and (parameter_mean is not None or parameter_cov is not None):
            raise InvalidInputError("parameter_mean/parameter_cov given, but the model has no "
                                    "parameters p (build it with Model(p=...))",
                                    argument='parameter_cov')
        p0 = (np.zeros(n_par) if parameter_mean is None
              else as_vector(parameter_mean, "parameter_mean", n_par))
        p_cov = (np.zeros((n_par, n_par)) if parameter_cov is None
                 else as_psd(parameter_cov, "parameter_cov", n_par))
        x0 = as_vector(initial_mean, "initial_mean", n)
        d0 = as_vector(bias_mean, "bias_mean", nd)
        sigma_b = as_vector(bias_random_walk, "bias_random_walk")
        if sigma_b.size == 1:
            sigma_b = np.full(nd, float(sigma_b[0]))
        if sigma_b.size != nd or np.any(sigma_b < 0):
            raise InvalidInputError(f"bias_random_walk must be one or {nd} values >= 0",
                                    argument='bias_random_walk')
        self.noise_cov = as_psd(noise_cov, "noise_cov", model.nw)
        self._bias_q = np.diag(sigma_b**2)
        self._noise = _noise_by_name(model, measurement_noise)
        self.mean = np.concatenate([x0, d0, p0])
        self.cov = np.zeros((n + nd + n_par, n + nd + n_par))
        self.cov[:n, :n] = as_psd(initial_cov, "initial_cov", n)
        self.cov[n:n + nd, n:n + nd] = as_psd(bias_cov, "bias_cov", nd)
        self.cov[n + nd:, n + nd:] = p_cov

    @property
    def state_mean(self) -> np.ndarray:
        """The estimate ``x̂`` of the state."""
        return self.mean[: self.model.nx].copy()

    @property
    def state_cov(self) -> np.ndarray:
        """The covariance of ``x̂``."""
        n = self.model.nx
        return self.cov[:n, :n].copy()

    @property
    def bias_mean(self) -> np.ndarray:
        """The estimate ``d̂`` of the systematic error."""
        n = self.model.nx
        return self.mean[n:n + self.model.nd].copy()

    @property
    def bias_cov(self) -> np.ndarray:
        """The covariance of ``d̂``."""
        n, nd = self.model.nx, self.model.nd
        return self.cov[n:n + nd, n:n + nd].copy()

    @property
    def parameter_mean(self) -> np.ndarray:
        """The estimate ``p̂`` of the constant measurement parameters (empty without)."""
        return self.mean[self.model.nx + self.model.nd:].copy()

    @property
    def parameter_cov(self) -> np.ndarray:
        """The covariance of ``p̂``."""
        k = self.model.nx + self.model.nd
        return self.cov[k:, k:].copy()

    def as_gaussian_set(self) -> GaussianSet:
        """The estimate as a set of densities with a one-point mean set ``E(x̂, 0)``.

        Returns
        -------
        GaussianSet
            ``(E(x̂, 0), P_xx)``: the state block of the mean and covariance; the
            systematic error ``d`` is left out.
        """
        return GaussianSet(Ellipsoid.point(self.state_mean), self.state_cov)

    def predict(self, u: object) -> np.ndarray:
        """Predict with input ``u``; returns the augmented mean ``(x̂, d̂, p̂)``.

        The prediction of the class Notes, ``x̂⁺ = a(x̂, u, 0, d̂)``, ``d̂⁺ = d̂``,
        ``p̂⁺ = p̂`` and ``P⁺ = F P Fᵀ + blkdiag(B_w C_w B_wᵀ, diag(σ_b²), 0)``.

        Parameters
        ----------
        u : array_like, shape (nu,)
            The input applied during the step.

        Returns
        -------
        numpy.ndarray, shape (n + nd + n_parameters,)
            A copy of the new augmented mean ``(x̂⁺, d̂⁺, p̂⁺)``.

        Raises
        ------
        TypeError
            If ``u`` is not an array of numbers.
        ValueError
            If ``u`` does not have length ``model.nu`` or holds NaN/inf, or the
            prediction is not finite (the previous estimate is kept).
        """
        n, nd = self.model.nx, self.model.nd
        x, d = self.mean[:n], self.mean[n:n + nd]
        value, a_x, a_d, a_w = self.model.evaluate_batch(x, as_vector(u, "u", self.model.nu),
                                                         None, d)
        f = np.eye(self.mean.size)
        f[:n, :n], f[:n, n:n + nd] = a_x[0], a_d[0]
        q = np.zeros_like(self.cov)
        q[:n, :n] = a_w[0] @ self.noise_cov @ a_w[0].T
        q[n:n + nd, n:n + nd] = self._bias_q
        cov = f @ self.cov @ f.T + q
        self._commit(np.concatenate([value[0], self.mean[n:]]), 0.5 * (cov + cov.T),
                     "prediction")
        return self.mean.copy()

    def _commit(self, mean: np.ndarray, cov: np.ndarray, step: str) -> None:
        """Take the new estimate, or raise ``ValueError`` if it is not finite."""
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
            raise InvalidInputError(f"the EKF {step} gave a non-finite estimate (the model or "
                                    "its Jacobians returned NaN/inf at the current mean); the "
                                    "previous estimate is kept",
                                    argument="measurement" if step == "update" else "u")
        self.mean, self.cov = mean, cov

    def update(self, z: object, measurement: str | Sequence[str] | None = None) -> np.ndarray:
        """Update with the measured value(s) ``z``; returns the augmented mean.

        With ``H = [∂h/∂x, 0, ∂h/∂p]`` at ``(x̂, p̂)`` and ``K = P Hᵀ (H P Hᵀ + R)⁻¹``:
        ``(x̂, d̂, p̂) += K (z − h(x̂, p̂))`` and the Joseph form for ``P``; ``R``
        stacks the named measurements' noise block-diagonally.

        Parameters
        ----------
        z : array_like, shape (k,)
            The measured values, the named measurements' components stacked in the
            order of ``measurement`` (``k`` their total length).
        measurement : str or sequence of str, optional
            The measurement name(s); ``None`` (default) for the model's only one.

        Returns
        -------
        numpy.ndarray, shape (n + nd + n_parameters,)
            A copy of the updated augmented mean ``(x̂, d̂, p̂)``.

        Raises
        ------
        TypeError
            If ``z`` is not an array of numbers or a measurement name not a str.
        ValueError
            If ``measurement`` is omitted for a model with several measurements,
            names an unknown measurement or one given no ``measurement_noise``;
            ``z`` has the wrong length or holds NaN/inf; the innovation covariance
            ``H P Hᵀ + R`` is singular; or the update is not finite. The previous
            estimate is then kept.
        """
        names = measurement_names(self.model, measurement)
        r_cov = _stacked_noise(self._noise, names)
        z_vec = as_vector(z, "z", r_cov.shape[0])
        n, k = self.model.nx, self.model.nx + self.model.nd
        x = self.mean[:n]
        if self.model.n_parameters == 0:
            evaluated = [self.model.measure_batch(x, name) for name in names]
            h = np.concatenate([v[0] for v, _ in evaluated])
            H = np.zeros((h.size, self.mean.size))
            H[:, :n] = np.concatenate([j[0] for _, j in evaluated], axis=0)
        else:
            rows = [self.model.measure_parametric_batch(x[None], self.mean[None, k:], name)
                    for name in names]
            h = np.concatenate([v[0] for v, _, _ in rows])
            H = np.zeros((h.size, self.mean.size))
            H[:, :n] = np.concatenate([j[0] for _, j, _ in rows], axis=0)
            H[:, k:] = np.concatenate([j[0] for _, _, j in rows], axis=0)
        K = gain_matrix(self.cov, H, r_cov)
        self._commit(self.mean + K @ (z_vec - h), joseph(self.cov, K, H, r_cov), "update")
        return self.mean.copy()
