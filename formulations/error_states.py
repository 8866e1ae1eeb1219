"""Planning over the filter's error states: a constant is carried, never drawn anew.

A :class:`~formulations.PlanningProblem` given an :class:`~setnmpc.Ellipsoid` bias set
re-draws the systematic error ``d`` at every predicted step (the paper's
:class:`~setnmpc.PerStep` model). Given the error models themselves, it predicts the
augmented state of :class:`setnmpc.StructuredSetFilter`,

    z = (x, e_c, e_r),   x⁺ = a(x, u, w, d(d_s, e_c, e_r)),   e_c⁺ = e_c,   e_r⁺ = e_r + δ,

with the per-step inputs ``(d_s, δ) ∈ E_s`` (the per-step blocks and a drift's
increments, :meth:`setnmpc.structured_models.Layout.step_bias_set`). A constant
``e_c`` then keeps its set — the learned one when it is learned — and its correlation
with ``x`` through the whole tree; a drift grows by its rate per step; a per-step
error is new every step as before. The rewards read the first ``nx`` coordinates of
``z``, which are ``x``. Measurement parameters (landmark offsets) do not enter the
dynamics, so they are not planning states: a scheduled update of a measurement that
reads them is refused.

The augmented model is built once per ``(model, errors)`` and cached, so the planners'
compiled kernels (keyed by the model) are compiled once per run, not per step.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from setnmpc import Ellipsoid, Ellipsotope, GaussianSet, Model
from setnmpc.errors import DimensionError, InvalidTypeError
from setnmpc.structured_models import Layout, dynamics_model, layout
from setnmpc.systematic import Box, Constant, Drift, ErrorModel, PerStep, as_error_models


@dataclass(frozen=True)
class ErrorStates:
    """How a planning problem's state extends the user's model by its error states.

    Attributes
    ----------
    model : Model
        The user's model ``x⁺ = a(x, u, w, d)``.
    errors : tuple of ErrorModel
        The error models of ``d`` (model order).
    layout : Layout
        Rows of ``z = (x, e_c, e_r)`` and columns of the per-step input.
    """

    model: Model
    errors: tuple[ErrorModel, ...]
    layout: Layout

    @property
    def nx(self) -> int:
        """Rows of ``x`` (the first rows of ``z``)."""
        return self.model.nx

    @property
    def size(self) -> int:
        """Rows of ``z`` (the planning state)."""
        return self.layout.n_dyn

    def planning_state(self, augmented: GaussianSet) -> GaussianSet:
        """The planning state ``(x, e_c, e_r)`` of a filter's augmented set.

        Parameters
        ----------
        augmented : GaussianSet
            :attr:`setnmpc.StructuredSetFilter.augmented_state` (over ``(x, e_c, e_r, p)``,
            with the learned sets of learned constants), or a set over ``z`` itself.

        Returns
        -------
        GaussianSet
            Its exact projection onto the first :attr:`size` rows.

        Raises
        ------
        InvalidTypeError
            If ``augmented`` is not a :class:`~setnmpc.GaussianSet`.
        DimensionError
            If it has fewer than :attr:`size` rows (``argument="augmented"``): the
            state ``x`` alone does not say how ``x`` and the constants are correlated.
        """
        if not isinstance(augmented, GaussianSet):
            raise InvalidTypeError("augmented must be a GaussianSet, got "
                                   f"{type(augmented).__name__}", argument="augmented")
        if augmented.dim < self.size:
            raise DimensionError(f"augmented has {augmented.dim} rows; the planning state "
                                 f"(x, constant and drifting errors) has {self.size}: pass "
                                 "the filter's augmented_state, not its state",
                                 argument="augmented")
        rows = np.arange(self.size)
        if not augmented.is_structured:
            if augmented.dim == self.size:
                return augmented
            ms = augmented.mean_set
            return GaussianSet._new(ms.center[rows], ms.shape[np.ix_(rows, rows)],
                                    augmented.cov[np.ix_(rows, rows)])
        mean_set = cast(Ellipsotope, augmented.mean_set)  # structured: an Ellipsotope
        if augmented.dim > self.size:
            mean_set = mean_set._project(rows)
        return GaussianSet._new_structured(self._drifts_in_their_boxes(mean_set),
                                           augmented.cov[np.ix_(rows, rows)])

    def _drifts_in_their_boxes(self, mean_set: Ellipsotope) -> Ellipsotope:
        """Each drift's rows reset to its box where the carried set is wider than it.

        A drift never leaves its box ``B`` (``Drift``), but the filter's set of ``e_r``
        grows by the rate at every step and is not cut by ``B``. Where it is wider than
        ``B`` along any coordinate, the drift's rows of every generator and term are
        zeroed and ``B`` is appended as its own generators: the set
        ``Π_{¬r} M × B ⊇ M ∩ {e_r ∈ B}`` holds every member the truth can be (sound),
        without the drift's correlation with ``x``, which a set wider than ``B`` no
        longer carries usefully.
        """
        center = mean_set.center.copy()
        gens = mean_set._generators.copy()
        terms = [t.copy() for t in mean_set._terms]
        changed = False
        for rows, _, model in self.layout.drifts:
            bound = model.bound
            if not isinstance(bound, Box):
                continue
            half = mean_set._project(rows).half_widths()
            if not np.any(half > bound.half_widths):
                continue
            changed = True
            gens[rows] = 0.0
            for t in terms:
                t[rows] = 0.0
            center[rows] = bound.center
            box = np.zeros((mean_set.dim, len(rows)))
            box[rows, np.arange(len(rows))] = bound.half_widths
            gens = np.hstack([gens, box])
        if not changed:
            return mean_set
        return Ellipsotope(center, gens, terms)


_CACHE: weakref.WeakKeyDictionary[Model, list[tuple[tuple, Model, ErrorStates]]] = (
    weakref.WeakKeyDictionary())
_LOCK = threading.Lock()


def _key(errors: tuple[ErrorModel, ...]) -> tuple:
    """A value key of error models (their arrays by bytes)."""
    out: list[tuple] = []
    for m in errors:
        bound = m.bound
        arrays = ((bound.center, bound.half_widths) if isinstance(bound, Box)
                  else (bound.center, bound.shape))
        extra = (np.asarray(m.rate).tobytes(),) if isinstance(m, Drift) else ()
        learn = (bool(m.learn),) if isinstance(m, Constant) else ()
        out.append((type(m).__name__, type(bound).__name__,
                    *(np.asarray(a, dtype=float).tobytes() for a in arrays), *extra, *learn))
    return tuple(out)


def carry_errors(model: Model, errors: ErrorModel | Sequence[ErrorModel]
                 ) -> tuple[Model, Ellipsoid, ErrorStates | None]:
    """The planning model, per-step bias set and error states of ``errors``.

    Parameters
    ----------
    model : Model
        The user's model.
    errors : ErrorModel or sequence of ErrorModel
        :class:`~setnmpc.PerStep`, :class:`~setnmpc.Constant`, :class:`~setnmpc.Drift`
        (one for all of ``d`` or one per consecutive block; dimensions add to ``nd``).

    Returns
    -------
    model : Model
        ``model`` itself when every error is per-step, else the augmented model over
        ``z = (x, e_c, e_r)`` (cached per ``(model, errors)``).
    bias_set : Ellipsoid
        The bound of the per-step inputs: ``E(d̂, D)`` for one :class:`PerStep`,
        the trace-optimal outer bound of the per-step blocks and drift increments
        otherwise.
    states : ErrorStates or None
        ``None`` when every error is per-step.

    Raises
    ------
    InvalidTypeError, InvalidInputError
        When ``errors`` are not error models or do not cover ``model.nd``
        (``argument="bias_set"``).
    """
    if not isinstance(errors, (PerStep, Constant, Drift, Sequence)) or isinstance(errors, str):
        raise InvalidTypeError(f"bias_set must be an Ellipsoid of dimension {model.nd} or "
                               "error models (PerStep, Constant, Drift), got "
                               f"{type(errors).__name__}", argument="bias_set")
    models = as_error_models(errors, model.nd, "bias_set")
    lay = layout(model, models, ())
    if all(isinstance(m, PerStep) for m in models):
        first = models[0].bound
        bias = first if len(models) == 1 and isinstance(first, Ellipsoid) else lay.step_bias_set()
        return model, bias, None
    key = _key(models)
    with _LOCK:
        for k, aug, states in _CACHE.get(model, []):
            if k == key:
                return aug, states.layout.step_bias_set(), states
    aug = dynamics_model(model, models, lay, measurements=True)
    states = ErrorStates(model, models, lay)
    with _LOCK:
        _CACHE.setdefault(model, []).append((key, aug, states))
    return aug, lay.step_bias_set(), states
