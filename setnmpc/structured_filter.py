"""The set-of-densities filter on structured mean sets (constant and drifting errors)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from .densities import GaussianSet
from .ellipsoid import Ellipsoid
from .ellipsotope import Ellipsotope
from .errors import DimensionError, InvalidInputError, InvalidTypeError
from .estimation import (
    EstimateLost,
    _noise_by_name,
    _stacked_noise,
    _validity_limits,
    validity_loss,
)
from .folding import FOLD_METHODS
from .learnability import unobserved_constants
from .learning import Learned, Over, learned_view, theta_columns
from .linearization import check_fit_options, check_model
from .model import Model
from .structured_models import Layout, dynamics_model, layout, measurement_model
from .structured_prediction import (
    Gain,
    Moments,
    StructuredState,
    predict_structured,
    update_structured,
)
from .systematic import Constant, ErrorModel, PerStep, as_error_models
from .update import measurement_names
from .validation import as_bool, as_choice, as_int, as_psd, as_real, as_vector

#: Default number of exactly kept (foldable) terms of the mean set.
DEFAULT_WINDOW = 10


def initial_structured_state(initial_set: GaussianSet, lay: Layout) -> StructuredState:
    """Embed the prior over ``x`` and the error bounds into ``z``.

    Box-bounded constants and drifts become generators ``Π`` at their rows,
    ellipsoid-bounded constants persistent terms; the prior's own generators and
    terms keep their ``x`` rows. ``C = blkdiag(C₀, 0)``. Learned constants add
    ``lay.n_learned`` accumulator rows after ``z`` (all zero: nothing learned yet).
    """
    size, n, total = lay.size, lay.n, lay.total
    ms = initial_set.mean_set
    prior = ms if isinstance(ms, Ellipsotope) else Ellipsotope.from_ellipsoid(ms)
    center = np.zeros(total)
    center[:n] = prior.center
    gens = [np.vstack([prior.generators, np.zeros((total - n, prior.generators.shape[1]))])]
    persistent: list[np.ndarray] = []
    learned_gens: list[int] = []
    learned_terms: list[tuple[int, int]] = []
    n_gen = prior.generators.shape[1]
    for block in lay.constants:
        center[block.rows] = block.center
        col = np.zeros((total, block.root.shape[1]))
        col[block.rows] = block.root
        if block.learn and block.box:
            learned_gens += range(n_gen, n_gen + col.shape[1])
        elif block.learn:
            learned_terms.append((len(persistent), col.shape[1]))
        if block.box:
            n_gen += col.shape[1]
        (gens if block.box else persistent).append(col)
    for rows, _, drift in lay.drifts:
        center[rows] = drift.center
        col = np.zeros((total, rows.size))
        col[rows] = np.diag(drift.bound.half_widths)
        gens.append(col)
    terms = [np.vstack([t, np.zeros((total - n, t.shape[1]))]) for t in prior.terms]
    cov = np.zeros((size, size))
    cov[:n, :n] = initial_set.cov
    learned, moments = None, None
    if lay.n_learned:
        learned = Learned(size, np.array(learned_gens, dtype=int),
                          tuple(j for j, _ in learned_terms),
                          tuple(k for _, k in learned_terms))
        r = lay.n_learned
        moments = Moments(np.zeros((r, r)), np.zeros((n, r)))
    return StructuredState(Ellipsotope._new(center, np.hstack(gens), [*persistent, *terms]),
                           cov, len(persistent), learned, moments)


class StructuredSetFilter:
    """Recursive set-of-densities estimator with constant and drifting errors carried exactly.

    Parameters
    ----------
    model : Model
        Dynamics ``a(x, u, w, d)`` and measurements ``h(x, p)``.
    initial_set : GaussianSet
        The prior over ``x`` (an :class:`Ellipsoid` or :class:`Ellipsotope` mean set).
    noise_cov : array_like, shape (nw, nw)
        ``C_w`` of the process noise.
    errors : PerStep, Constant, Drift or a sequence of them
        The systematic error ``d``: one model for all of it or one per consecutive
        block of components (their dimensions add up to ``model.nd``).
    measurement_noise : array_like or mapping
        ``R`` per measurement name (one matrix for a one-sensor model).
    parameters : Constant or sequence of Constant, optional
        Bounds of the model's measurement parameters ``p`` (required when
        ``model.n_parameters > 0``).
    measurement_bias : mapping, optional
        ``R_s`` per measurement name: a bounded bias ``e ∈ E(0, R_s)`` new at every
        measurement (a term ``K R_s^{1/2}``).
    gain : {"kalman", "combined"}
        The update gain (see ``setnmpc.structured_prediction.update_structured``).
    lam : float
        ``λ ≥ 0`` of the combined gain.
    window : int
        The most foldable terms kept exactly (``>= 1``; default
        ``DEFAULT_WINDOW``); constant errors are never folded.
    fold : {"smallest", "adjacent"}
        Which terms a full window folds (``setnmpc.folding``): ``"smallest"``
        (default, today's results) or ``"adjacent"`` (neighbours in arrival order;
        on a double integrator ×1.44 of the exact per-step part after 2,000
        predictions at window 40, against ×9.7 for ``"smallest"``).
    points_per_axis, jacobian_weight, inflate
        The fit options, as for :class:`setnmpc.SetOfDensitiesFilter`.
    validity_limits : mapping of int to float, optional
        Largest meaningful half-width of mean set ⊕ κσ per state index; when one is
        exceeded an :class:`EstimateLost` is recorded (``lost``) and a warning given.
    validity_kappa : float
        ``κ`` of the validity check.
    learning_confidence : float
        ``1 − α`` in ``(0, 1)`` of the learned constants' sets (default 0.999; used
        only with ``Constant(..., learn=True)``, see ``setnmpc.learning``).
    confidence_over : {"run", "step"}
        ``"run"`` (default): the truth lies in the learned set at every step of the
        run with probability ``≥ 1 − α`` (union bound, ``α_k = 6α/(π²k²)`` at the
        ``k``-th update); ``"step"``: at each step with probability ``≥ 1 − α``.

    Raises
    ------
    TypeError, ValueError
        For arguments of the wrong type, dimension or value, each naming the
        argument: a model with parameters but no ``parameters`` bound, error
        models that do not cover ``model.nd``, a window below 1, a
        ``learning_confidence`` outside ``(0, 1)`` or a learned constant no
        measurement depends on (nothing to learn from; ``argument`` names
        ``errors`` or ``parameters``), ...

    Notes
    -----
    With only :class:`PerStep` errors this is the paper's filter on an exact sum
    instead of an outer one: the window keeps the last terms exact and folds the
    older ones. The state it reports (:attr:`state`) is the exact projection of
    the augmented set onto ``x``.
    """

    def __init__(self, model: Model, initial_set: GaussianSet, noise_cov: object,
                 errors: ErrorModel | Sequence[ErrorModel], measurement_noise: object, *,
                 parameters: Constant | Sequence[Constant] | None = None,
                 measurement_bias: Mapping[str, object] | None = None,
                 gain: Gain = "combined", lam: float = 1.0, window: int = DEFAULT_WINDOW,
                 points_per_axis: int = 1, jacobian_weight: float = 1.0, inflate: bool = True,
                 validity_limits: Mapping[int, float] | None = None,
                 validity_kappa: float = 3.0, learning_confidence: float = 0.999,
                 confidence_over: Over = "run", fold: str = "smallest") -> None:
        self.model = check_model(model)
        if not isinstance(initial_set, GaussianSet):
            raise InvalidTypeError("initial_set must be a GaussianSet, got "
                                   f"{type(initial_set).__name__}", argument="initial_set")
        if initial_set.dim != model.nx:
            raise DimensionError(f"initial_set must have dimension {model.nx}, got "
                                 f"{initial_set.dim}", argument="initial_set")
        self.noise_cov = as_psd(noise_cov, "noise_cov", model.nw)
        self.errors = as_error_models(errors, model.nd, "errors")
        if model.n_parameters and parameters is None:
            raise InvalidInputError(f"the model has {model.n_parameters} measurement "
                                    "parameters p; give their bound as parameters=Constant(...)",
                                    argument="parameters")
        self.parameters = (() if parameters is None
                           else as_error_models(parameters, model.n_parameters, "parameters"))
        self._noise = _noise_by_name(model, measurement_noise)
        self._bias = ({} if measurement_bias is None
                      else _noise_by_name(model, dict(measurement_bias)))
        self.gain: Gain = cast(Gain, as_choice(gain, "gain", ("kalman", "combined")))
        self.lam = as_real(lam, "lam", minimum=0.0)
        self.window = as_int(window, "window", minimum=1)
        self.fold = as_choice(fold, "fold", FOLD_METHODS)
        self._m, self._weight = check_fit_options(points_per_axis, jacobian_weight)
        self._inflate = as_bool(inflate, "inflate")
        self.layout = layout(model, self.errors, self.parameters)
        self._dyn = dynamics_model(model, self.errors, self.layout)
        self._meas = measurement_model(model, self.layout)
        self.learning_confidence = as_real(learning_confidence, "learning_confidence",
                                           minimum=0.0, strict=True)
        if self.learning_confidence >= 1.0:
            raise InvalidInputError("learning_confidence must be < 1 (a level 1 - alpha), got "
                                    f"{self.learning_confidence!r}",
                                    argument="learning_confidence")
        self.confidence_over: Over = cast(Over, as_choice(confidence_over, "confidence_over",
                                                          ("run", "step")))
        if self.layout.n_learned:
            blind = unobserved_constants(self._dyn, self._meas, self.layout,
                                         initial_set.mean_set.center, model.nu)
            if blind:
                raise InvalidInputError(
                    f"learn=True on constant(s) {blind} of {blind[0][0]} that no measurement "
                    "depends on: there is nothing to learn them from", argument=blind[0][0])
        self._state = initial_structured_state(initial_set, self.layout)
        self.updates = 0
        self._view: tuple[StructuredState, Ellipsotope] | None = None
        self._choice: dict[int, int] = {}
        self.validity_limits = _validity_limits(validity_limits, model.nx)
        self.validity_kappa = as_real(validity_kappa, "validity_kappa", minimum=0.0)
        self.last_residual = 0.0
        self.last_gain: np.ndarray | None = None
        self.steps = 0
        self.lost: EstimateLost | None = None
        self._check_validity()

    @property
    def bias_set(self) -> Ellipsoid:
        """An ellipsoid around every value ``d`` may take (for planners and logs)."""
        shape = np.zeros((self.model.nd, self.model.nd))
        center = np.zeros(self.model.nd)
        start = 0
        for m in self.errors:
            sl = slice(start, start + m.dim)
            center[sl] = m.bound.center
            if isinstance(m, PerStep):
                shape[sl, sl] = m.bound.shape
            elif isinstance(m, Constant):
                shape[sl, sl] = m.bounding_shape()
            else:
                shape[sl, sl] = m.bound.bounding_shape()
            start += m.dim
        return Ellipsoid._new(center, shape)

    def _mean_set(self) -> Ellipsotope:
        """The mean set over ``z``: the carried one, or its learned view (cached)."""
        s = self._state
        if s.learned is None:
            return s.mean_set
        if self._view is None or self._view[0] is not s:
            noise = np.zeros((0, 0)) if s.moments is None else s.moments.noise
            self._view = (s, learned_view(s.mean_set, s.learned, noise,
                                          self.learning_confidence, self.confidence_over,
                                          self.updates, np.arange(self.model.nx),
                                          self._choice))
        return self._view[1]

    @property
    def augmented_state(self) -> GaussianSet:
        """The set over ``z = (x, e_c, e_r, p)`` (with learned constants: learned)."""
        return GaussianSet._new_structured(self._mean_set(), self._state.cov)

    @property
    def state(self) -> GaussianSet:
        """The exact projection onto ``x``: ``(proj_x M, C_xx)``."""
        n = self.model.nx
        return GaussianSet._new_structured(self._mean_set()._project(np.arange(n)),
                                           self._state.cov[:n, :n])

    @property
    def learned(self) -> Learned | None:
        """Where the learned constants live in the carried set (``None``: none)."""
        return self._state.learned

    def constant_set(self, index: int) -> Ellipsotope:
        """The set of one constant block (learned when it was declared ``learn=True``).

        Parameters
        ----------
        index : int
            The block's position in ``layout.constants`` (the constants of
            ``errors`` in order, then those of ``parameters``).

        Returns
        -------
        Ellipsotope
            The projection of :attr:`augmented_state`'s mean set onto the block's rows.
        """
        block = self.layout.constants[as_int(index, "index", minimum=0,
                                             maximum=len(self.layout.constants) - 1)]
        return self._mean_set()._project(block.rows)

    def information(self) -> np.ndarray:
        """``M_k`` of the learned coordinates ``θ`` (``p = p₀ + Π θ``).

        Returns
        -------
        numpy.ndarray, shape (r, r)
            ``Σ_i S_iᵀ Σ_i⁻¹ S_i`` (zero before the first update; ``(0, 0)`` without
            learned constants).
        """
        s = self._state
        if s.learned is None:
            return np.zeros((0, 0))
        rows = theta_columns(s.mean_set, s.learned)[s.learned.start:]
        return 0.5 * (rows + rows.T)

    def half_widths(self) -> np.ndarray:
        """Half-widths of the mean set along every state coordinate.

        Returns
        -------
        numpy.ndarray, shape (nx,)
            ``‖G_i‖₁ + Σ_j ‖L_j[i]‖`` for each state row ``i`` (exact supports).
        """
        return self._mean_set().half_widths()[:self.model.nx]

    def _check_validity(self) -> None:
        if self.lost is not None:
            return
        n = self.model.nx
        sig = np.sqrt(np.clip(np.diagonal(self._state.cov)[:n], 0.0, None))
        half = self.half_widths() + self.validity_kappa * sig
        self.lost = validity_loss(half, self.validity_limits, self.steps,
                                  "structured set-of-densities")

    def predict(self, u: ArrayLike) -> GaussianSet:
        """Predict with input ``u`` (``setnmpc.structured_prediction.predict_structured``).

        Parameters
        ----------
        u : array_like, shape (nu,)
            The input.

        Returns
        -------
        GaussianSet
            The new :attr:`state`.
        """
        u_vec = as_vector(u, "u", self.model.nu)
        self._state, self.last_residual = predict_structured(
            self._state, u_vec, self._dyn, self.layout, self.noise_cov, self._m,
            self._weight, self._inflate, self.window, self.fold)
        self.steps += 1
        self._check_validity()
        return self.state

    def update(self, z: ArrayLike, measurement: str | Sequence[str] | None = None
               ) -> GaussianSet:
        """Update with ``z`` of ``measurement`` (names stacked, as the ellipsoidal filter).

        Parameters
        ----------
        z : array_like, shape (k,)
            The measured values.
        measurement : str or sequence of str, optional
            The measurement name(s); ``None`` for the model's only one.

        Returns
        -------
        GaussianSet
            The new :attr:`state`.

        Raises
        ------
        InvalidInputError
            When a measurement has no ``measurement_noise``.
        """
        names = measurement_names(self.model, measurement)
        for name in names:
            if name not in self._noise:
                raise InvalidInputError(f"measurement {name!r} has no measurement_noise",
                                        argument="measurement")
        r_cov = _stacked_noise(self._noise, names)
        z_vec = as_vector(z, "z", r_cov.shape[0])
        r_bias = None
        if any(name in self._bias for name in names):
            zero = {name: np.zeros_like(r) for name, r in self._noise.items()}
            r_bias = _stacked_noise({**zero, **self._bias}, names)
        self._state, self.last_gain = update_structured(
            self._state, z_vec, names, self._meas, self.layout, r_cov, r_bias, self.gain,
            self.lam, self._m, self._weight, self._inflate, self.window, self.fold)
        self.updates += 1
        self._check_validity()
        return self.state
