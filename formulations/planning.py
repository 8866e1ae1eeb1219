"""The planning problem: predict a set of densities along an input sequence and score it.

The cumulative reward of an input sequence ``u_0, …, u_{N−1}`` from the set ``S_0``
is (eq. 17 of Hekler et al. [1]_ with the set reward)

    V = Σ_{i=0}^{N−1} [ r(S_i) + q(u_i) ] + r_T(S_N),     S_{i+1} = predict(S_i, u_i),

where ``r``/``q`` are the state and input parts of the stage reward and ``r_T``
the terminal reward. Planners in :mod:`solvers` maximise ``V``. Scheduled
measurement updates of the predicted sets use the Kalman gain or the combined gain
of Noack et al. [2]_.

References
----------
.. [1] A. Hekler, D. Lyons, B. Noack and U. D. Hanebeck, "Nonlinear model predictive
   control considering stochastic and systematic uncertainties with sets of
   densities", Proc. IEEE International Conference on Control Applications (CCA),
   2010.
.. [2] B. Noack, F. Pfaff and U. D. Hanebeck, "Optimal Kalman gains for combined
   stochastic and set-membership state estimation", Proc. IEEE Conference on
   Decision and Control (CDC), 2012.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import accumulate

import numpy as np
from numpy.typing import ArrayLike

from setnmpc import Ellipsoid, GaussianSet, Model
from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError, SolverError
from setnmpc.linearization import check_batch_sets, check_fit_options
from setnmpc.prediction import _predict_batch
from setnmpc.update import Gain, _update_batch, measurement_rows
from setnmpc.validation import as_bool, as_choice, as_float_array, as_int, as_psd, as_real

from .distance import batch_sqrt, distance_socp
from .error_states import ErrorStates, carry_errors
from .geometry import Wall
from .moving import wall_at
from .rewards import DistanceFunction, SetReward

#: ``μ`` of :meth:`PlanningProblem.planning_set`: 0 is tight along the direction
#: and inflates the others most, large values give the trace-optimal ellipsoid.
#: At 0.2 the walking robot's landmark-bias set is 8 % wider than exact along the
#: wall normal with a heading half-width of 13° (trace-optimal: 40 % and 11°,
#: exact 10.6°).
PLANNING_TIGHTNESS_MIX = 0.2


@dataclass(frozen=True)
class ScheduledMeasurement:
    """A measurement the planner knows will be taken after ``step`` predictions.

    Its update shrinks the predicted shapes and covariances; neither depends on the
    measured value, so the planner can apply it before the value exists.

    Attributes
    ----------
    step : int
        1-based index of the predicted set it updates (``1..N``).
    name : str
        The model's measurement function.
    noise_cov : ndarray
        ``R`` of the measurement noise.
    bias_shape : ndarray or None
        ``R_s``: a systematic measurement error bounded by ``E(0, R_s)``, if any.

    Raises
    ------
    InvalidTypeError
        If ``step`` is not an integer (``1.5`` would match no prediction step) or
        ``name`` is not a string.
    InvalidInputError
        If ``noise_cov`` or ``bias_shape`` is not a symmetric PSD matrix (of one size).
    """

    step: int
    name: str
    noise_cov: np.ndarray
    bias_shape: np.ndarray | None = None

    def __post_init__(self) -> None:
        # a float step (1.5) would match no prediction step and never be applied
        object.__setattr__(self, "step", as_int(self.step, "step", minimum=1))
        if not isinstance(self.name, str):
            raise InvalidTypeError(f"name must be a measurement name (str), got {self.name!r}",
                                   argument="name")
        object.__setattr__(self, "noise_cov", as_psd(self.noise_cov, "noise_cov"))
        if self.bias_shape is not None:
            object.__setattr__(self, "bias_shape", as_psd(self.bias_shape, "bias_shape",
                                                          len(self.noise_cov)))


@dataclass(frozen=True)
class PlanningProblem:
    """A max–min planning problem over sets of densities.

    Attributes
    ----------
    model : Model
        Symbolic dynamics ``x⁺ = a(x, u, w, d)`` (and measurements).
    noise_cov : ndarray
        Covariance ``C_w`` of the stochastic noise ``w``.
    bias_set : Ellipsoid, ErrorModel or sequence of ErrorModel
        Bound ``E(d̂, D)`` of the systematic error ``d``, new at every predicted step
        (an :class:`~setnmpc.Ellipsoid` means :class:`~setnmpc.PerStep`); or the error
        models themselves (:class:`~setnmpc.Constant`, :class:`~setnmpc.Drift`,
        :class:`~setnmpc.PerStep`, one per consecutive block of ``d``). With a
        constant or drifting error the problem plans over the error states
        (``formulations.error_states``): ``model`` becomes the augmented model over
        ``z = (x, e_c, e_r)``, ``bias_set`` the bound of the per-step inputs, and
        ``error_states`` says where ``x`` and the errors live; a constant then keeps
        its set (learned or not) and its correlation with ``x`` through the horizon,
        and the planners take a set over ``z``
        (``ErrorStates.planning_state`` of the
        filter's ``augmented_state``).
    horizon : int
        ``N ≥ 1``.
    stage_reward : SetReward
        ``g(S, u) = r(S) + q(u)``.
    terminal_reward : SetReward or None
        ``r_T``; ``None`` uses ``stage_reward``'s state part.
    inputs : ndarray or None
        Discrete input set ``U`` as rows ``(K, nu)`` (a 1-D array means ``nu = 1``).
    input_bounds : (ndarray, ndarray) or None
        Box ``lo ≤ u ≤ hi`` for continuous planners.
    measurements : tuple of ScheduledMeasurement
        Updates applied to the predicted sets (measurement-aware planning).
    points_per_axis, jacobian_weight, inflate
        Options of :func:`setnmpc.predict_batch`.
    gain, gain_weight
        Gain of the scheduled updates (``"kalman"`` or ``"combined"``) and its ``λ``.
    time : int
        The plant's step at which ``S_0`` is given (default 0). The ``i``-th predicted
        set is scored by the rewards at time ``time + i``
        (:meth:`stage_reward_at`), which matters for moving walls
        (:class:`formulations.MovingWall`); a closed loop passes
        ``dataclasses.replace(problem, time=t)`` at step ``t``. Rewards that do not
        change with time ignore it.
    blocks : tuple of int or None
        Move blocking: the input of decision ``j`` is held for ``b_j`` steps,
        ``u_t = v_j`` for ``t_j ≤ t < t_j + b_j`` with ``t_j = Σ_{i<j} b_i`` and
        ``Σ_j b_j = N``, so a tree planner searches ``len(blocks)`` levels instead
        of ``N``; ``None`` (default) gives every step its own input. The value ``V``
        is unchanged: :meth:`evaluate` of the held sequence of ``N`` inputs
        (:meth:`held_sequence`) scores a blocked plan.
    error_states : ErrorStates or None
        Set at construction when ``bias_set`` holds constant or drifting error models
        (``None`` otherwise); not given by users.

    Raises
    ------
    TypeError
        If ``model`` is not a :class:`~setnmpc.Model`, a reward not a
        ``formulations.rewards.SetReward``, an entry of ``measurements`` not a
        :class:`ScheduledMeasurement`, ``horizon`` or ``points_per_axis`` not an
        integer, or ``jacobian_weight`` not a number.
    ValueError
        If ``bias_set`` is not an ellipsoid of dimension ``nd``, ``noise_cov`` not
        PSD of size ``nw``, ``horizon < 1``, a fit option out of range, a reward
        reads a state coordinate the model lacks, neither ``inputs`` nor
        ``input_bounds`` is given or either is malformed, or a scheduled
        measurement lies outside ``1..N`` or names no measurement of the model,
        or ``blocks`` holds a block ``< 1`` or does not sum to ``horizon``
        (:class:`~setnmpc.errors.InvalidInputError`, ``argument="blocks"``; a
        non-integer block is an :class:`~setnmpc.errors.InvalidTypeError`).
    """

    model: Model
    noise_cov: np.ndarray
    bias_set: Ellipsoid
    horizon: int
    stage_reward: SetReward
    terminal_reward: SetReward | None = None
    inputs: np.ndarray | None = None
    input_bounds: tuple[np.ndarray, np.ndarray] | None = None
    measurements: tuple[ScheduledMeasurement, ...] = field(default_factory=tuple)
    points_per_axis: int = 1
    jacobian_weight: float = 1.0
    inflate: bool = False
    gain: Gain = "kalman"
    gain_weight: float = 1.0
    blocks: tuple[int, ...] | None = None
    time: int = 0
    error_states: ErrorStates | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.model, Model):
            raise InvalidTypeError("model must be a setnmpc.Model, got "
                                   f"{type(self.model).__name__}",
                                   argument='model')
        if not isinstance(self.bias_set, Ellipsoid):
            if self.error_states is not None:
                raise InvalidInputError("this problem already plans over error states; "
                                        "give bias_set as the Ellipsoid of its per-step "
                                        "inputs, or build the problem from the user's "
                                        "model", argument="bias_set")
            model, bias, states = carry_errors(self.model, self.bias_set)
            object.__setattr__(self, "model", model)
            object.__setattr__(self, "bias_set", bias)
            object.__setattr__(self, "error_states", states)
        elif self.error_states is not None and (
                not isinstance(self.error_states, ErrorStates)
                or self.error_states.size != self.model.nx):
            raise InvalidInputError("error_states does not describe this problem's model "
                                    "(it is set by PlanningProblem from error models)",
                                    argument="error_states")
        if not isinstance(self.bias_set, Ellipsoid) or self.bias_set.dim != self.model.nd:
            raise InvalidInputError(f"bias_set must be an Ellipsoid of dimension {self.model.nd}",
                                    argument='bias_set')
        object.__setattr__(self, "noise_cov", as_psd(self.noise_cov, "noise_cov", self.model.nw))
        object.__setattr__(self, "horizon", as_int(self.horizon, "horizon", minimum=1))
        # checked where given, not at the first prediction
        m, _ = check_fit_options(self.points_per_axis, self.jacobian_weight)
        object.__setattr__(self, "points_per_axis", m)
        for name in ("stage_reward", "terminal_reward"):
            rew = getattr(self, name)
            if (rew is not None or name == "stage_reward") and not isinstance(rew, SetReward):
                raise InvalidTypeError(f"{name} must be a SetReward, got {type(rew).__name__}",
                                       argument=name)
            need = getattr(rew, "required_dim", None)
            if rew is not None and need is not None and need() > self.model.nx:
                part = _widest_part(rew, self.model.nx)
                raise DimensionError(f"{name}{part} reads state coordinate {need() - 1}, but "
                                     f"the model has only {self.model.nx} states",
                                     argument=name)
        object.__setattr__(self, "time", as_int(self.time, "time"))
        as_choice(self.gain, "gain", ("kalman", "combined"))
        object.__setattr__(self, "gain_weight", as_real(self.gain_weight, "gain_weight",
                                                        minimum=0.0))
        as_bool(self.inflate, "inflate")
        if self.blocks is not None:
            object.__setattr__(self, "blocks", check_blocks(self.blocks, self.horizon))
        if self.inputs is None and self.input_bounds is None:
            raise InvalidInputError("give a discrete input set (inputs) or input_bounds")
        if self.inputs is not None:
            object.__setattr__(self, "inputs", self._input_rows(self.inputs))
        if self.input_bounds is not None:
            if not isinstance(self.input_bounds, (tuple, list)) or len(self.input_bounds) != 2:
                raise InvalidTypeError("input_bounds must be a pair (lo, hi) of vectors, got "
                                       f"{self.input_bounds!r}", argument="input_bounds")
            lo, hi = (np.atleast_1d(as_float_array(b, "input_bounds")) for b in self.input_bounds)
            if lo.shape != (self.model.nu,) or hi.shape != (self.model.nu,):
                raise InvalidInputError("input_bounds must be two vectors of length "
                                        f"{self.model.nu}",
                                        argument='input_bounds')
            if np.any(lo > hi) or not np.all(np.isfinite(lo) & np.isfinite(hi)):
                raise InvalidInputError("input_bounds must be finite with lo <= hi",
                                        argument='input_bounds')
            object.__setattr__(self, "input_bounds", (lo, hi))
        for meas in self.measurements:
            if not isinstance(meas, ScheduledMeasurement):
                raise InvalidTypeError("measurements must hold ScheduledMeasurement entries",
                                       argument='measurements')
            if not 1 <= meas.step <= self.horizon:
                raise InvalidInputError("a scheduled measurement step must lie in "
                                        f"1..{self.horizon}, "
                                        f"got {meas.step}")
            if meas.name not in self.model.measurement_names:
                extra = ("" if self.error_states is None else
                         " (over error states a measurement that reads measurement "
                         "parameters p cannot be scheduled: p is not a planning state)")
                raise InvalidInputError(f"the model has no measurement {meas.name!r}{extra}",
                                        argument="measurements")
            k = self.model.measurement_dim(meas.name)
            if meas.noise_cov.shape != (k, k):
                raise DimensionError(f"the scheduled measurement {meas.name!r} has {k} "
                                     f"components, but its noise_cov has shape "
                                     f"{meas.noise_cov.shape}", argument="noise_cov")

    def _input_rows(self, inputs: ArrayLike) -> np.ndarray:
        arr = as_float_array(inputs, "inputs")
        if arr.ndim == 1 and self.model.nu == 1:
            arr = arr.reshape(-1, 1)
        if arr.ndim != 2 or arr.shape[1] != self.model.nu or arr.shape[0] == 0:
            raise InvalidInputError("inputs must be a non-empty set of rows of length "
                                    f"{self.model.nu}, "
                                    f"got shape {np.shape(inputs)}", argument='inputs')
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError("inputs contains NaN or inf", argument='inputs')
        return arr

    @property
    def block_lengths(self) -> tuple[int, ...]:
        """``(b_1, …, b_L)``: ``blocks``, or ``N`` ones without blocking."""
        return (1,) * self.horizon if self.blocks is None else self.blocks

    @property
    def block_starts(self) -> tuple[int, ...]:
        """``(t_1, …, t_L)``: the step at which each decision's input is first applied."""
        return tuple(accumulate(self.block_lengths[:-1], initial=0))

    def held_sequence(self, decisions: ArrayLike) -> np.ndarray:
        """The ``N`` inputs ``u_t = v_j`` of ``L`` decisions ``v_j``, each held ``b_j`` steps.

        Parameters
        ----------
        decisions : array_like, shape (L, nu) or (L,)
            One input per block (``(L,)`` for a model with one input).

        Returns
        -------
        numpy.ndarray, shape (N, nu)
            The held sequence.

        Raises
        ------
        InvalidInputError
            If ``decisions`` does not have ``L = len(block_lengths)`` rows of ``nu``.
        """
        arr = as_float_array(decisions, "decisions")
        lengths = self.block_lengths
        if arr.ndim == 1 and self.model.nu == 1:
            arr = arr.reshape(-1, 1)
        if arr.shape != (len(lengths), self.model.nu):
            raise InvalidInputError(f"decisions must have shape ({len(lengths)}, "
                                    f"{self.model.nu}), got {np.shape(decisions)}",
                                    argument="decisions")
        return np.repeat(arr, lengths, axis=0)

    @property
    def terminal(self) -> SetReward:
        """The terminal reward ``r_T`` (the stage reward's state part by default)."""
        return self.stage_reward if self.terminal_reward is None else self.terminal_reward

    @property
    def time_varying(self) -> bool:
        """Whether a reward changes with the plant's time (a moving wall)."""
        return self.stage_reward.time_varying or self.terminal.time_varying

    def stage_reward_at(self, step: int) -> SetReward:
        """The stage reward of ``S_step``: ``stage_reward.at_time(time + step)``.

        Parameters
        ----------
        step : int
            The index of the predicted set, ``0..N−1`` (the planner's step).

        Returns
        -------
        SetReward
            ``stage_reward`` itself when it does not change with time.
        """
        return self.stage_reward.at_time(self.time + step)

    def terminal_at(self) -> SetReward:
        """The terminal reward of ``S_N``: ``terminal.at_time(time + N)``.

        Returns
        -------
        SetReward
            ``terminal`` itself when it does not change with time.
        """
        return self.terminal.at_time(self.time + self.horizon)

    def check_initial_set(self, state_set: GaussianSet, *, strict: bool = False,
                          distance: DistanceFunction | None = None) -> list[str]:
        """Warn (or raise) when the mean set of ``state_set`` meets a wall the rewards measure.

        Every wall member of the rewards' :meth:`~SetReward.obstacles` (moving ones at
        ``time``) is measured against the mean set's position projection
        ``E(Pos c, Pos X Posᵀ)``: a centre inside the member, or a zero distance,
        is an overlap. A bounding-ball bound decides most members without a solve.

        Parameters
        ----------
        state_set : GaussianSet
            ``S_0`` (a structured set is checked through :meth:`planning_set`).
        strict : bool
            Raise instead of warning.
        distance : DistanceFunction, optional
            Exact distance for the members the bound does not decide; default
            ``reference_distance``.

        Returns
        -------
        list of str
            One description per overlapping member (empty when the set is clear).

        Warns
        -----
        ObstacleOverlapWarning
            Naming the wall, unless ``strict``.

        Raises
        ------
        InvalidInputError
            With ``strict=True`` (``argument="state_set"``), naming the wall;
            an :class:`~setnmpc.errors.InvalidTypeError` if ``state_set`` is not a
            :class:`~setnmpc.GaussianSet` of the model's dimension.
        """
        if not isinstance(state_set, GaussianSet) or state_set.dim != self.model.nx:
            raise InvalidTypeError(f"state_set must be a GaussianSet of dimension "
                                   f"{self.model.nx}{self.state_hint}", argument="state_set")
        dist = reference_distance if distance is None else distance
        state_set = self.planning_set(state_set)
        found: list[str] = []
        seen: set[int] = set()
        for name, reward in (("stage_reward", self.stage_reward),
                             ("terminal_reward", self.terminal)):
            for wall, position in reward.obstacles():
                idx = list(position)
                c = state_set.center[idx]
                x = state_set.mean_set.shape[np.ix_(idx, idx)]
                radius = float(np.sqrt(max(np.linalg.eigvalsh(x).max(initial=0.0), 0.0)))
                for member in wall_at(wall, self.time).members:
                    if id(member) in seen:
                        continue
                    seen.add(id(member))
                    gap = float(member.distance_to(c))
                    if gap > radius:
                        continue
                    if gap > 0 and float(dist(c[None], x[None], member)[0]) > 1e-9 * (
                            1.0 + radius):
                        continue
                    found.append(f"{member!r} (an obstacle of {name}, at time {self.time})")
        if found:
            message = ("the initial mean set intersects " + "; ".join(found)
                       + ": every plan starts in violation")
            if strict:
                raise InvalidInputError(message, argument="state_set")
            warnings.warn(message, ObstacleOverlapWarning, stacklevel=2)
        return found

    def predict_step(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     inputs: np.ndarray, step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sets ``S_step`` from ``S_{step−1}`` for a batch: prediction, then scheduled updates.

        Every :class:`ScheduledMeasurement` with this ``step`` is applied, in order,
        with the problem's gain and fit options (the measured value is not needed).

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres of the mean sets of ``S_{step−1}``.
        shapes : numpy.ndarray, shape (B, n, n)
            Their shapes.
        covs : numpy.ndarray, shape (B, n, n)
            Their covariances.
        inputs : numpy.ndarray, shape (B, nu)
            The input applied to each set.
        step : int
            The index of the predicted sets, ``1..N``.

        Returns
        -------
        centers : numpy.ndarray, shape (B, n)
            Centres of ``S_step``.
        shapes : numpy.ndarray, shape (B, n, n)
            Shapes of their mean sets.
        covs : numpy.ndarray, shape (B, n, n)
            Their covariances.

        Raises
        ------
        InvalidInputError
            If the sets are not finite, symmetric PSD batches of the model's
            dimension, ``inputs`` are not finite rows of length ``nu`` (a
            :class:`~setnmpc.DimensionError`), or ``step`` is not an integer ``>= 1``.
        BatchError
            Naming the batch index of a predicted set that is not finite or not PSD.
        """
        c, x, cov = check_batch_sets(centers, shapes, covs, self.model.nx)
        u = as_float_array(inputs, "inputs")
        if u.ndim != 2 or u.shape[1] != self.model.nu or u.shape[0] not in (1, len(c)) \
                or not np.all(np.isfinite(u)):
            raise DimensionError(f"inputs must be finite rows ({len(c)}, {self.model.nu}), "
                                 f"got shape {u.shape}", argument="inputs")
        step = as_int(step, "step", minimum=1)
        if len(c) == 0:  # an empty batch predicts to an empty batch
            return c.copy(), x.copy(), cov.copy()
        return self._predict_step(c, x, cov, u, step)

    def _predict_step(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                      inputs: np.ndarray, step: int
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The kernel of :meth:`predict_step`: it trusts its arguments (the planners' hot path).

        For sets this problem's own steps produced (finite, symmetric PSD, checked
        when they were computed) and inputs from its checked input set; the
        problem's own fields were checked at construction. User code calls
        :meth:`predict_step`.

        Parameters
        ----------
        centers, shapes, covs : numpy.ndarray
            ``S_{step−1}``, ``(B, n)``, ``(B, n, n)``, ``(B, n, n)``.
        inputs : numpy.ndarray, shape (B, nu) or (1, nu)
            The input applied to each set.
        step : int
            The index of the predicted sets, ``1..N``.

        Returns
        -------
        tuple of numpy.ndarray
            ``(centers, shapes, covs)`` of ``S_step``, as :meth:`predict_step`.
        """
        m, weight = self.points_per_axis, float(self.jacobian_weight)
        pred = _predict_batch(centers, shapes, covs, inputs, self.model, self.noise_cov,
                              self.bias_set, m, weight, self.inflate)
        c, x, cov = pred.centers, pred.shapes, pred.covs
        for meas in self.measurements:
            if meas.step == step:
                names, rows, _ = measurement_rows(self.model, meas.name)
                upd = _update_batch(c, x, cov, self.model, names, rows, meas.noise_cov,
                                    meas.bias_shape, None, self.gain, self.gain_weight, m,
                                    weight, self.inflate)
                c, x, cov = upd.centers, upd.shapes, upd.covs
        return c, x, cov

    #: Temporary old name of ``_predict_step``, the kernel of :meth:`predict_step`: the
    #: planners in ``solvers.planning`` (``_discrete``, ``_multistage``, restructured on
    #: another branch) still call it.
    predict_step_trusted = _predict_step

    @property
    def state_hint(self) -> str:
        """What a planner's start set must be, for error messages ('' without error states)."""
        if self.error_states is None:
            return ""
        return (" (x and the error states: pass problem.error_states.planning_state("
                "filter.augmented_state))")

    def planning_set(self, state_set: GaussianSet) -> GaussianSet:
        """The ellipsoidal set the planners predict from (``state_set`` when it is one).

        A structured mean set (:class:`setnmpc.Ellipsotope`) is replaced by an
        ellipsoid that contains it, tight along the stage reward's direction of
        interest (``SetReward.tight_direction``, e.g. the wall normal) up to the
        mix ``PLANNING_TIGHTNESS_MIX`` (weights ``√(ℓᵀX_jℓ) + μ √tr X_j``), so
        the worst member of the planned sets is scored conservatively: the
        planner's predictions enclose the exact structured ones up to the fit.

        Parameters
        ----------
        state_set : GaussianSet
            The estimate.

        Returns
        -------
        GaussianSet
            ``state_set`` or ``(E(c, X_b), C)``.

        Raises
        ------
        InvalidTypeError
            If ``state_set`` is not a :class:`~setnmpc.GaussianSet`.
        DimensionError
            If its dimension is not the model's ``nx`` (``argument="state_set"``).
        """
        if not isinstance(state_set, GaussianSet):
            raise InvalidTypeError("state_set must be a GaussianSet, got "
                                   f"{type(state_set).__name__}", argument="state_set")
        if state_set.dim != self.model.nx:
            raise DimensionError(f"state_set has dimension {state_set.dim}, the model "
                                 f"{self.model.nx} states{self.state_hint}",
                                 argument="state_set")
        if not state_set.is_structured:
            return state_set
        ms = state_set.mean_set
        direction = self.stage_reward.tight_direction(state_set.center)
        if self.error_states is not None and direction is not None:
            shape = ms._bounding_shape_along(  # type: ignore[attr-defined]
                self._horizon_directions(state_set.center, direction), PLANNING_TIGHTNESS_MIX)
        else:
            shape = ms._bounding_shape(direction, PLANNING_TIGHTNESS_MIX)  # type: ignore[attr-defined]
        return GaussianSet._new(state_set.center, shape, state_set.cov)

    def _horizon_directions(self, center: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """The wall normal pulled back to ``z_0`` along the horizon: rows ``ℓ_0..ℓ_N``.

        ``ℓ_0 = n`` and ``ℓ_kᵀ = nᵀ J_{k−1} ⋯ J_0`` with ``J_i = ∂a/∂z`` along the
        centre's trajectory under the middle input of :attr:`inputs` (zero noise, the
        per-step errors at their centre). Over error states a constant reaches the
        wall only through the predicted steps (``ℓ_0`` has no error component), so a
        bound tight along ``ℓ_0`` alone may be loose by several times along the
        constants; tight along every ``ℓ_k`` it is near-exact where the rewards look
        (:meth:`setnmpc.Ellipsotope._bounding_shape_along`).
        """
        if self.inputs is not None:
            u = self.inputs[len(self.inputs) // 2]
        elif self.input_bounds is not None:
            u = 0.5 * (self.input_bounds[0] + self.input_bounds[1])
        else:
            u = np.zeros(self.model.nu)
        d = self.bias_set.center
        z = np.asarray(center, dtype=float)
        jac = np.eye(z.shape[0])
        rows = [normal]
        for _ in range(self.horizon):
            a_z, _, _ = self.model.jacobians(z, u, None, d)
            jac = a_z @ jac
            z = np.asarray(self.model.step(z, u, None, d), dtype=float)
            rows.append(normal @ jac)
        eye = np.eye(z.shape[0])
        rows.extend(eye[self.error_states.nx:])  # type: ignore[union-attr]
        return np.array(rows)

    def predict_sequence(self, state_set: GaussianSet, inputs: ArrayLike) -> list[GaussianSet]:
        """``[S_0, S_1, …, S_N]`` along one input sequence of length ``N``.

        Parameters
        ----------
        state_set : GaussianSet
            ``S_0``.
        inputs : array_like, shape (N, nu)
            The input sequence (shape ``(N,)`` for a model with one input).

        Returns
        -------
        list of GaussianSet
            ``N + 1`` sets, ``state_set`` first.

        Raises
        ------
        ValueError
            If ``inputs`` does not have shape ``(N, nu)``.
        """
        seq = self._sequence(inputs)
        state_set = self.planning_set(state_set)
        c = state_set.center[None]
        x = state_set.mean_set.shape[None]
        cov = state_set.cov[None]
        sets = [state_set]
        for i, u in enumerate(seq):
            c, x, cov = self.predict_step(c, x, cov, u[None], i + 1)
            sets.append(GaussianSet(Ellipsoid(c[0], x[0]), cov[0]))
        return sets

    def _sequence(self, inputs: ArrayLike) -> np.ndarray:
        seq = as_float_array(inputs, "inputs")
        if seq.ndim == 1 and self.model.nu == 1:
            seq = seq.reshape(-1, 1)
        if seq.shape != (self.horizon, self.model.nu):
            raise InvalidInputError(f"an input sequence must have shape ({self.horizon}, "
                                    f"{self.model.nu}), got {np.shape(inputs)}")
        return seq

    def evaluate(self, state_set: GaussianSet, inputs: Sequence[float] | np.ndarray,
                 distance: DistanceFunction | None = None) -> float:
        """Cumulative reward ``V`` of one input sequence from ``state_set``.

        Parameters
        ----------
        state_set : GaussianSet
            ``S_0``.
        inputs : array_like, shape (N, nu)
            The input sequence (shape ``(N,)`` for a model with one input).
        distance : DistanceFunction, optional
            The distance function of the rewards; default ``reference_distance``,
            the exact SOCP of ``formulations.distance``.

        Returns
        -------
        float
            ``V``, the stage rewards of ``S_0..S_{N−1}`` and the inputs plus the
            terminal reward of ``S_N``.

        Raises
        ------
        TypeError
            If ``state_set`` is not a :class:`~setnmpc.GaussianSet`.
        ValueError
            If ``inputs`` does not have shape ``(N, nu)`` or the reward is not finite.
        SolverError
            If the default distance's SOCP is not solved to optimality.
        """
        if not isinstance(state_set, GaussianSet):
            raise InvalidTypeError("state_set must be a GaussianSet, got "
                                   f"{type(state_set).__name__}",
                                   argument='state_set')
        dist = reference_distance if distance is None else distance
        sets = self.predict_sequence(state_set, inputs)
        seq = self._sequence(inputs)
        c = np.array([s.center for s in sets])
        x = np.array([s.mean_set.shape for s in sets])
        cov = np.array([s.cov for s in sets])
        if self.stage_reward.time_varying:
            # each S_i against the walls at its own time, time + i
            stage = np.concatenate([self.stage_reward_at(i).state_values(
                c[i:i + 1], x[i:i + 1], cov[i:i + 1], dist) for i in range(self.horizon)])
        else:
            stage = self.stage_reward.state_values(c[:-1], x[:-1], cov[:-1], dist)
        stage = stage + self.stage_reward.input_values(seq)
        final = self.terminal_at().state_values(c[-1:], x[-1:], cov[-1:], dist)
        value = float(np.sum(stage) + final[0])
        if not np.isfinite(value):
            raise InvalidInputError("the reward returned a non-finite value",
                                    argument="stage_reward")
        return value


class ObstacleOverlapWarning(UserWarning):
    """The initial mean set meets a wall (:meth:`PlanningProblem.check_initial_set`)."""


def _widest_part(reward: SetReward, nx: int) -> str:
    """`` (part j, Kind)`` for the first part of a sum that reads beyond ``nx`` states."""
    for j, part in enumerate(getattr(reward, "parts", ())):
        need = getattr(part, "required_dim", None)
        if need is not None and need() > nx:
            return f" (part {j}, {type(part).__name__})"
    return ""


def check_blocks(blocks: object, horizon: int) -> tuple[int, ...]:
    """``blocks`` as a tuple of integers ``>= 1`` that sum to ``horizon``.

    Raises
    ------
    InvalidTypeError
        If ``blocks`` is not a sequence of integers.
    InvalidInputError
        If it is empty, holds a block ``< 1``, or its sum is not ``horizon``.
    """
    if isinstance(blocks, (str, bytes)) or not isinstance(blocks, (Sequence, np.ndarray)):
        raise InvalidTypeError(f"blocks must be a sequence of integers, got {blocks!r}",
                               argument="blocks")
    out = tuple(as_int(b, "blocks", minimum=1) for b in blocks)
    if not out or sum(out) != horizon:
        raise InvalidInputError(f"blocks must sum to the horizon {horizon}, got {out!r} "
                                f"(sum {sum(out)})", argument="blocks")
    return out


def reference_distance(centers: np.ndarray, shapes: np.ndarray, wall: Wall) -> np.ndarray:
    """Exact distances by the cvxpy/Clarabel SOCP (the reference), minimum over a union.

    Raises :class:`setnmpc.errors.SolverError` (a ``RuntimeError``) when Clarabel
    does not report an optimal solution: an inaccurate solve never becomes a reward.
    """
    _, _, sqrts = batch_sqrt(shapes)
    out = np.full(len(centers), np.inf)
    for member in wall.members:
        res = distance_socp(member, len(centers)).solve(centers, sqrts)
        if res.status != "optimal":
            raise SolverError(f"Clarabel returned {res.status!r} for the distance SOCP "
                              f"against {member!r}; use solvers.exact_distance_batch for "
                              "fallbacks", status=res.status, method="socp",
                              solver="CLARABEL (via cvxpy)")
        out = np.minimum(out, res.distances)
    return out
