"""The augmented models a structured set of densities is predicted and updated with.

Constant and drifting systematic errors, and constant measurement parameters,
become *error states* of an augmented state

    z = (x, e_c, e_r, p):  x the model's state, e_c the constant components of ``d``,
                           e_r the drifting ones, p the measurement parameters,

with the dynamics ``x⁺ = a(x, u, w, d)`` (``d`` assembled from the per-step
components ``d_s``, ``e_c`` and ``e_r`` in the model's order), ``e_c⁺ = e_c``,
``e_r⁺ = e_r + δ`` (``δ`` the bounded increment of a drift) and ``p⁺ = p``. The
per-step inputs of the augmented dynamics are ``(d_s, δ)``. Two
:class:`~setnmpc.Model` objects are built once: one over ``(x, e_c, e_r)`` for the
prediction (the dynamics never see ``p``) and one over ``(x, p)`` for the update
(the measurements never see ``e_c, e_r``), so each fit runs in the coordinates its
function depends on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .ellipsoid import Ellipsoid
from .ellipsotope import outer_sum_shape
from .errors import InvalidInputError
from .model import Model
from .systematic import Box, Constant, Drift, ErrorModel, PerStep


@dataclass(frozen=True)
class ConstantBlock:
    """One constant error block: its rows in ``z`` and its root ``Π`` (``e = ê + Π ξ``)."""

    rows: np.ndarray
    center: np.ndarray
    root: np.ndarray
    box: bool
    """Box bounds are carried as generators, ellipsoidal ones as a persistent term."""
    learn: bool = False
    """Whether the block is learned from the data (``Constant(..., learn=True)``)."""


@dataclass(frozen=True)
class Layout:
    """Where every error lives in the augmented state ``z`` and the per-step input."""

    n: int
    n_constant: int
    n_drift: int
    n_parameters: int
    step_models: tuple[tuple[np.ndarray, PerStep], ...]
    """Per-step blocks: their columns in the per-step input ``(d_s, δ)`` and model."""
    constants: tuple[ConstantBlock, ...]
    """Constant blocks of ``d`` and of ``p`` (rows in ``z``)."""
    drifts: tuple[tuple[np.ndarray, np.ndarray, Drift], ...]
    """Drift blocks: their rows in ``z``, their columns of ``δ`` in the per-step input."""
    n_step: int
    """Columns of the per-step input (at least 1: an unused zero-width one if none)."""

    @property
    def n_dyn(self) -> int:
        """Size of the prediction's state ``(x, e_c, e_r)``."""
        return self.n + self.n_constant + self.n_drift

    @property
    def size(self) -> int:
        """Size of ``z``."""
        return self.n_dyn + self.n_parameters

    @property
    def n_learned(self) -> int:
        """Number of learned coordinates ``θ`` (the accumulator rows after ``z``)."""
        return sum(b.root.shape[1] for b in self.constants if b.learn)

    @property
    def total(self) -> int:
        """Rows of the carried mean set: ``z`` and the learning accumulator."""
        return self.size + self.n_learned

    @property
    def measured_rows(self) -> np.ndarray:
        """Rows of ``(x, p)`` in ``z`` (the update's coordinates)."""
        return np.concatenate([np.arange(self.n), np.arange(self.n_dyn, self.size)])

    def step_bias_set(self) -> Ellipsoid:
        """An ellipsoid around the per-step inputs ``(d_s, δ)`` (the fits' domain).

        The product of the blocks is enclosed by the trace-optimal outer sum of their
        embedded shapes (exact for one block); a drift's increment box by its
        segments. An empty per-step input is one unused zero-width component.
        """
        center = np.zeros(self.n_step)
        shapes = []
        for cols, model in self.step_models:
            center[cols] = model.bound.center
            full = np.zeros((self.n_step, self.n_step))
            full[np.ix_(cols, cols)] = model.bound.shape
            shapes.append(full)
        for _, cols, drift in self.drifts:
            for col, rate in zip(cols, drift.rate, strict=True):
                seg = np.zeros((self.n_step, self.n_step))
                seg[col, col] = rate * rate
                shapes.append(seg)
        shape = outer_sum_shape(shapes) if shapes else np.zeros((self.n_step, self.n_step))
        return Ellipsoid._new(center, shape)


def layout(model: Model, errors: tuple[ErrorModel, ...],
           parameters: tuple[ErrorModel, ...]) -> Layout:
    """Assign ``z`` rows and per-step columns to the error blocks (model order).

    Raises
    ------
    ValueError
        If a measurement parameter's model is not :class:`Constant` (a per-step
        measurement error is a ``measurement_bias``).
    """
    n = model.nx
    n_c = sum(m.dim for m in errors if isinstance(m, Constant))
    n_r = sum(m.dim for m in errors if isinstance(m, Drift))
    n_p = sum(m.dim for m in parameters)
    n_dyn = n + n_c + n_r
    step_models, constants, drifts = [], [], []
    col = row_c = row_r = 0
    n_s = sum(m.dim for m in errors if isinstance(m, PerStep))
    for m in errors:
        if isinstance(m, PerStep):
            step_models.append((np.arange(col, col + m.dim), m))
            col += m.dim
        elif isinstance(m, Constant):
            rows = np.arange(n + row_c, n + row_c + m.dim)
            constants.append(ConstantBlock(rows, m.center, m.root(), isinstance(m.bound, Box),
                                           m.learn))
            row_c += m.dim
        else:
            rows = np.arange(n + n_c + row_r, n + n_c + row_r + m.dim)
            cols = np.arange(n_s + row_r, n_s + row_r + m.dim)
            drifts.append((rows, cols, m))
            row_r += m.dim
    row_p = n_dyn
    for m in parameters:
        if not isinstance(m, Constant):
            raise InvalidInputError("parameters must be Constant error models (a per-step "
                                    "measurement error is a measurement_bias), got "
                                    f"{type(m).__name__}", argument="parameters")
        rows = np.arange(row_p, row_p + m.dim)
        constants.append(ConstantBlock(rows, m.center, m.root(), isinstance(m.bound, Box),
                                       m.learn))
        row_p += m.dim
    return Layout(n, n_c, n_r, n_p, tuple(step_models), tuple(constants), tuple(drifts),
                  max(1, n_s + n_r))


def _symbols(model: Model) -> Any:
    return ca.SX if model.is_sx else ca.MX


def dynamics_model(model: Model, errors: tuple[ErrorModel, ...], lay: Layout, *,
                   measurements: bool = False) -> Model:
    """The prediction's model over ``(x, e_c, e_r)`` with per-step input ``(d_s, δ)``.

    Parameters
    ----------
    model : Model
        The user's model.
    errors : tuple of ErrorModel
        Its systematic errors, covering ``model.nd``.
    lay : Layout
        :func:`layout` of ``model`` and ``errors``.
    measurements : bool
        Also give the augmented model every measurement of ``model`` that does not
        read measurement parameters, as ``h(z) = h(x)`` (the planners' scheduled
        updates need them; the filter updates in :func:`measurement_model`'s
        coordinates instead).

    Returns
    -------
    Model
        ``x⁺ = a(x, u, w, d(d_s, e_c, e_r))``, ``e_c⁺ = e_c``, ``e_r⁺ = e_r + δ``.
    """
    sym = _symbols(model)
    n, n_c, n_r = lay.n, lay.n_constant, lay.n_drift
    z = sym.sym("z", lay.n_dyn)
    u = sym.sym("u", model.nu)
    w = sym.sym("w", model.nw) if model.nw else None
    step = sym.sym("d", lay.n_step)
    pieces, col, row_c, row_r = [], 0, n, n + n_c
    for m in errors:
        if isinstance(m, PerStep):
            pieces.append(step[col:col + m.dim])
            col += m.dim
        elif isinstance(m, Constant):
            pieces.append(z[row_c:row_c + m.dim])
            row_c += m.dim
        else:
            pieces.append(z[row_r:row_r + m.dim])
            row_r += m.dim
    d_full = ca.vertcat(*pieces) if pieces else sym(0, 1)
    a = model.dynamics_function(z[:n], u, w if w is not None else sym(0, 1), d_full)
    parts = [a]
    if n_c:
        parts.append(z[n:n + n_c])
    if n_r:
        parts.append(z[n + n_c:lay.n_dyn] + step[col:col + n_r])
    meas = None
    if measurements:
        meas = {name: model.measurement_function(name)(z[:n])
                for name in model.measurement_names if name not in model._meas_p}
    return Model(z, u, w, step, ca.vertcat(*parts), meas or None,
                 name=f"{model.name} (error states)")


def measurement_model(model: Model, lay: Layout) -> Model:
    """The update's model over ``(x, p)``: every measurement as ``h(x, p)``."""
    sym = _symbols(model)
    n, n_p = lay.n, lay.n_parameters
    z = sym.sym("z", n + n_p)
    x, p = z[:n], z[n:]
    meas = {}
    for name in model.measurement_names:
        fun = model._meas_p.get(name)
        meas[name] = (fun.function(x, p)[0] if fun is not None
                      else model.measurement_function(name)(x))
    return Model(z, None, None, None, z, meas,  # type: ignore[arg-type]
                 name=f"{model.name} (parameters)")
