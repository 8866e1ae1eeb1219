"""Discrete-time models from continuous-time right-hand sides: ``ẋ = f(x, u, w, d, p)``.

``from_ode`` (also :meth:`setnmpc.Model.from_ode`) integrates a continuous
right-hand side over one sampling interval ``Δt`` and returns the
:class:`~setnmpc.Model` of the map

    x⁺ = a(x, u, w, (d, p)) = Φ_Δt(x; u, w, d, p),

where ``Φ_Δt`` is the flow of ``ẋ = f`` with ``u``, ``w``, ``d`` and ``p`` held
constant over the interval (zero-order hold). Two discretizations:

* ``method="rk4"`` — ``substeps`` classical Runge–Kutta steps of ``h = Δt / k``,

      k₁ = f(x_j),  k₂ = f(x_j + h k₁/2),  k₃ = f(x_j + h k₂/2),  k₄ = f(x_j + h k₃),
      x_{j+1} = x_j + h (k₁ + 2k₂ + 2k₃ + k₄) / 6,

  written out symbolically in the user's kind (SX stays SX, so the compiled
  planner kernels and exact Jacobians of :class:`~setnmpc.Model` keep working);
* ``method="cvodes"`` or ``"idas"`` — CasADi's ``integrator`` (SUNDIALS, variable
  step, for stiff models). The model is then MX; its Jacobians are CasADi's
  forward sensitivities of the integrator.

Uncertain parameters ``p`` of the right-hand side are appended to the systematic
error: the model's ``d`` is ``vertcat(d, p)`` and :attr:`OdeModel.parameter_slice`
says which of its components are the parameters (bind them with a
:class:`~setnmpc.Constant` error model for a constant). Parameters the
*measurements* use (a sensor offset, a landmark's position error) become the model's
measurement parameters instead (``h(x, p)``, :attr:`~setnmpc.Model.n_parameters`),
bound by ``StructuredSetFilter(..., parameters=Constant(bound, learn=...))``; ``p``
may not enter both.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca

from .errors import InvalidInputError, InvalidTypeError
from .model import (
    _CONSTRUCTORS,
    Model,
    _check_expression,
    _check_symbol,
    _function,
    _rebuild,
    _symbol_kind,
)
from .validation import as_choice, as_int, as_real

METHODS = ("rk4", "cvodes", "idas")
NOISE_MODES = ("held", "additive")


class OdeModel(Model):
    """A :class:`~setnmpc.Model` discretized from a continuous right-hand side.

    Everything of :class:`~setnmpc.Model`, plus where it came from. Built by
    ``from_ode`` (:meth:`Model.from_ode`) or ``setnmpc.dompc.from_dompc``,
    which set the attributes below after construction.

    Parameters
    ----------
    x, u, w, d : casadi.SX or casadi.MX
        As for :class:`~setnmpc.Model`.
    dynamics : casadi expression
        The discretized map ``Φ_Δt`` (as ``Model``'s ``dynamics``).
    measurements : expression, sequence or mapping of expressions, optional
        As for :class:`~setnmpc.Model`.
    name : str
        A label for the model.
    p : casadi.SX or casadi.MX, optional
        Measurement parameters, as for :class:`~setnmpc.Model` (``from_ode`` appends its
        uncertain parameters to ``d`` instead).
    """

    parameter_slice: slice
    """The components of the model's ``d`` that are the uncertain parameters ``p``."""
    parameter_names: tuple[str, ...]
    """A name per parameter component (``p_0, p_1, …`` unless named)."""
    dt: float
    """The sampling time ``Δt``."""
    method: str
    """The discretization (``"rk4"``, ``"cvodes"``, ``"idas"``, or ``"discrete"``)."""

    def __reduce__(self) -> tuple:
        _, base = super().__reduce__()
        return (_rebuild_ode, (base, self.parameter_slice.start, self.parameter_slice.stop,
                               self.parameter_names, self.dt, self.method))


def _rebuild_ode(base: tuple, start: int, stop: int, names: tuple[str, ...], dt: float,
                 method: str) -> OdeModel:
    """Unpickle an :class:`OdeModel`."""
    model = _rebuild(*base)
    model.__class__ = OdeModel
    return _describe(model, slice(start, stop), names, dt, method)  # type: ignore[arg-type]


def _describe(model: OdeModel, parameters: slice, names: Sequence[str], dt: float,
              method: str) -> OdeModel:
    model.parameter_slice = parameters
    model.parameter_names = tuple(names)
    model.dt = dt
    model.method = method
    return model


def _parameter_names(names: object, size: int) -> tuple[str, ...]:
    if names is None:
        return tuple(f"p_{i}" for i in range(size))
    if isinstance(names, str) or not isinstance(names, Sequence) or not all(
            isinstance(n, str) for n in names):
        raise InvalidTypeError("parameter_names must be a sequence of str",
                               argument="parameter_names")
    if len(names) != size:
        raise InvalidInputError(f"parameter_names must have {size} entries (the length of p), "
                                f"got {len(names)}", argument="parameter_names")
    return tuple(names)


def rk4_step(f: ca.Function, x: Any, args: Sequence[Any], dt: float, substeps: int) -> Any:
    """``substeps`` classical RK4 steps of ``ẋ = f(x, *args)`` over ``dt`` (symbolic).

    Parameters
    ----------
    f : casadi.Function
        ``(x, *args) ↦ ẋ``.
    x : casadi.SX or casadi.MX
        The start state.
    args : sequence of casadi.SX or casadi.MX
        Held constant over the interval.
    dt : float
        The interval ``Δt``.
    substeps : int
        ``k``; the step is ``h = Δt / k``.

    Returns
    -------
    casadi.SX or casadi.MX
        ``x(Δt)`` of the RK4 scheme (module docstring).
    """
    h = dt / substeps
    for _ in range(substeps):
        k1 = f(x, *args)
        k2 = f(x + h / 2 * k1, *args)
        k3 = f(x + h / 2 * k2, *args)
        k4 = f(x + h * k3, *args)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _check_options(options: object) -> dict:
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InvalidTypeError("integrator_options must be a mapping of CasADi integrator "
                               f"options, got {type(options).__name__}",
                               argument="integrator_options")
    return dict(options)


def from_ode(x: Any, u: Any, w: Any, d: Any, rhs: object, dt: float,
             measurements: object = None, *, p: Any = None, method: str = "rk4",
             substeps: int = 4, noise: str = "held", name: str | None = None,
             parameter_names: Sequence[str] | None = None,
             integrator_options: Mapping[str, Any] | None = None) -> OdeModel:
    """A discrete-time :class:`~setnmpc.Model` from a continuous ``ẋ = f(x, u, w, d, p)``.

    Parameters
    ----------
    x, u, w, d : casadi.SX or casadi.MX
        Column-vector symbols as in :class:`~setnmpc.Model` (``w``, ``d`` may be
        ``None``). ``d`` holds the systematic errors that may change from step to
        step within their bound (a per-step bias); constant ones go in ``p``.
    rhs : casadi expression, shape (n, 1)
        ``f``, the time derivative of ``x``; depends on ``x, u, w, d, p`` only.
    dt : float
        The sampling time ``Δt > 0``.
    measurements : expression, sequence or mapping of expressions, optional
        ``h(x)`` as in :class:`~setnmpc.Model`.
    p : casadi.SX or casadi.MX, optional
        Uncertain parameters, constant over a run. Used by ``rhs``: the model's
        systematic error becomes ``vertcat(d, p)`` (``p`` after ``d``) and
        :attr:`OdeModel.parameter_slice` is ``slice(nd, nd + np)``. Used by the
        measurements: they are the model's measurement parameters (``h(x, p)``,
        ``n_parameters = np``, ``parameter_slice`` empty), not part of ``d``.
    method : {"rk4", "cvodes", "idas"}
        Fixed-step RK4 (the model keeps the symbols' kind) or CasADi's
        ``integrator`` (the model is MX).
    substeps : int
        RK4 steps per sampling interval, ``>= 1`` (ignored by the integrators).
    noise : {"held", "additive"}
        How ``w`` enters. ``"held"`` (default): ``w`` is held constant over the
        interval and integrated with the step wherever ``rhs`` uses it (a
        continuous disturbance, e.g. an acceleration), so its effect on ``x⁺`` is
        ``≈ Δt ∂f/∂w · w``. ``"additive"``: ``x⁺ = Φ_Δt(x; u, d, p) + w``, a
        discrete-time term after the step; ``rhs`` must not use ``w`` and ``w``
        must have ``n`` components.
    name : str, optional
        A label for the model (default ``"ode"``).
    parameter_names : sequence of str, optional
        A name per component of ``p``.
    integrator_options : mapping, optional
        Options of ``casadi.integrator`` (``abstol``, ``reltol``, ...).

    Returns
    -------
    OdeModel
        The model of ``x⁺ = Φ_Δt(x; u, w, d, p)`` (module docstring), with
        ``parameter_slice``, ``parameter_names``, ``dt`` and ``method``.

    Raises
    ------
    InvalidTypeError
        If a symbol or expression is not CasADi or kinds are mixed, or ``dt``,
        ``substeps`` or ``method`` has the wrong type.
    InvalidInputError
        If ``p`` enters both ``rhs`` and the measurements (``argument="p"``; write the
        dynamics' constant in ``d`` with a ``Constant`` error model, or split ``p``),
        ``rhs`` does not have ``n`` rows or depends on an undeclared symbol,
        ``dt <= 0``, ``substeps < 1``, ``method`` or ``noise`` is unknown, or the
        ``"additive"`` noise does not fit.
    """
    label = "ode" if name is None else name
    if not isinstance(label, str):
        raise InvalidTypeError(f"name must be a str, got {type(label).__name__}", argument="name")
    step = as_real(dt, "dt", minimum=0.0, strict=True)
    substeps = as_int(substeps, "substeps", minimum=1)
    method = as_choice(method, "method", METHODS)
    noise = as_choice(noise, "noise", NOISE_MODES)
    options = _check_options(integrator_options)
    kind = _symbol_kind(x, "x")
    xs, us, ws, ds, ps = (_check_symbol(s, n, kind) for s, n in
                          zip((x, u, w, d, p), ("x", "u", "w", "d", "p"), strict=True))
    if xs.numel() == 0:
        raise InvalidInputError("x must have at least one element", argument="x")
    f_expr = _check_expression(rhs, "rhs", kind, xs.size1())
    in_meas = ps.numel() > 0 and any(
        isinstance(e, (ca.SX, ca.MX)) and ca.depends_on(e, ps)
        for e in Model._named_measurements(measurements).values())
    if in_meas and ca.depends_on(f_expr, ps):
        raise InvalidInputError("p enters both rhs and the measurements; write the "
                                "dynamics' constant in d (with a Constant error model) and "
                                "keep p for the measurements, or split p", argument="p")
    meas_p = ps if in_meas else None
    dp = ds if in_meas else ca.vertcat(ds, ps)
    # p is appended to d (OdeModel.parameter_slice), so the right-hand side's inputs are x, u, w, d
    f = _function("rhs", [xs, us, ws, dp], [f_expr], "rhs", ("xdot",),
                  allowed=("x", "u", "w", "d"))
    if noise == "additive":
        if ca.depends_on(f_expr, ws):
            raise InvalidInputError("rhs must not use w with noise='additive' (w is added "
                                    "after the step)", argument="rhs")
        if ws.size1() != xs.size1():
            raise InvalidInputError(f"w must have {xs.size1()} components (the state "
                                    f"dimension) with noise='additive', got {ws.size1()}",
                                    argument="w")
    names = _parameter_names(parameter_names, ps.size1())
    if method == "rk4":
        syms: tuple[Any, ...] = (xs, us, ws, dp)
        x_next = rk4_step(f, xs, [us, ws, dp], step, substeps)
        meas = measurements
    else:
        syms = tuple(ca.MX.sym(n, s.size1()) for n, s in
                     zip(("x", "u", "w", "d"), (xs, us, ws, dp), strict=True))
        dae = {"x": xs, "p": ca.vertcat(us, ws, dp), "ode": f_expr}
        flow = ca.integrator("flow", method, dae, 0.0, step, options)
        x_next = flow(x0=syms[0], p=ca.vertcat(*syms[1:]))["xf"]
        p_mx = None if meas_p is None else ca.MX.sym("p", ps.size1())
        meas = _to_mx(measurements, xs, syms[0], meas_p, p_mx)
        meas_p = p_mx
    if noise == "additive":
        x_next = x_next + syms[2]
    model = OdeModel(syms[0], syms[1], syms[2], syms[3], x_next, meas, name=label, p=meas_p)
    nd = ds.size1()
    return _describe(model, slice(nd, nd) if in_meas else slice(nd, nd + ps.size1()), names,
                     step, method)


def _to_mx(measurements: object, x: Any, x_mx: ca.MX, p: Any = None,
           p_mx: ca.MX | None = None) -> dict[str, ca.MX]:
    """The measurement expressions in ``x`` (and ``p``) rewritten in MX symbols."""
    out = {}
    for i, (key, expr) in enumerate(Model._named_measurements(measurements).items()):
        label = f"measurements[{key!r}]"
        h = _check_expression(expr, label, type(x), None)
        if p is None or p_mx is None:
            out[key] = _function(f"h{i}", [x], [h], label, ("y",), allowed=("x",))(x_mx)
        else:
            out[key] = _function(f"h{i}", [x, p], [h], label, ("y",),
                                 allowed=("x", "p"))(x_mx, p_mx)
    return out


_CONSTRUCTORS["from_ode"] = from_ode
