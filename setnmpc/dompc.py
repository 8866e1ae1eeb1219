"""setnmpc models from do-mpc models, as they stand (do-mpc imported lazily).

A set-up ``do_mpc.model.Model`` holds its right-hand side as the CasADi function
``rhs(x, u, z, tvp, p, w)`` and its measurements as ``y(x, u, z, tvp, p, v)``.
:func:`from_dompc` maps its pieces onto a :class:`~setnmpc.Model`:

* ``_x``, ``_u`` — the state and the input;
* ``_w`` (process noise, ``set_rhs(..., process_noise=True)``) — the stochastic
  noise ``w``; do-mpc adds it to the right-hand side, so a continuous model
  integrates it with the step (``noise="held"`` of :func:`setnmpc.ode.from_ode`),
  a discrete one adds it after the step;
* ``_tvp`` (time-varying parameters) — systematic errors that may change from step
  to step within their bound: the first components of ``d``;
* ``_p`` (uncertain parameters) — constant systematic errors, appended after them:
  ``d = vertcat(tvp, p)``, with :attr:`~setnmpc.OdeModel.parameter_slice` the
  ``p`` components;
* ``_y`` (measurement equations) — the measurement ``"y"`` (all of them stacked)
  and one measurement per name; ``_v`` (measurement noise) is set to zero, since
  setnmpc adds measurement noise ``v ~ N(0, R)`` in its filters;
* ``_aux`` — optionally (``aux=True``) a measurement per auxiliary expression.

Algebraic states ``_z`` are refused: neither discretization of
:func:`~setnmpc.ode.from_ode` solves algebraic equations.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca

from .errors import InvalidInputError, InvalidTypeError, require_optional
from .model import _CONSTRUCTORS
from .ode import OdeModel, _describe, from_ode
from .validation import as_real


def _entries(struct: Any) -> list[tuple[str, int]]:
    """``(name, size)`` of a do-mpc structure's entries, the empty ``"default"`` left out."""
    out = []
    for key in struct.keys():
        size = int(struct[key].numel())
        if size:
            out.append((key, size))
    return out


def _labels(struct: Any) -> tuple[str, ...]:
    """A name per component: the entry's name, indexed when it has several."""
    return tuple(key if size == 1 else f"{key}[{i}]" for key, size in _entries(struct)
                 for i in range(size))


def _measurements(model: Any, kind: Any, x: Any, zeros: dict[str, Any], aux: bool
                  ) -> dict[str, Any]:
    """do-mpc's measurement (and aux) expressions in ``x`` alone, keyed by name."""
    y = model._meas_fun(x, zeros["u"], zeros["z"], zeros["tvp"], zeros["p"], zeros["v"])
    out: dict[str, Any] = {"y": y}
    start = 0
    for name, size in _entries(model._y):
        out[name] = y[start:start + size]
        start += size
    if aux:
        values = model._aux_expression_fun(x, zeros["u"], zeros["z"], zeros["tvp"], zeros["p"])
        start = 0
        for name, size in _entries(model._aux_expression):
            if name != "default":   # do-mpc's placeholder expression
                out[f"aux:{name}"] = values[start:start + size]
            start += size
    return out


def _check_measurements_in_x(model: Any, kind: Any, aux: bool) -> None:
    """Refuse measurement (and aux) expressions that read anything but the state."""
    sym = {n: kind.sym(n, getattr(model, f"n_{n}")) for n in ("x", "u", "z", "tvp", "p", "v")}
    y = model._meas_fun(sym["x"], sym["u"], sym["z"], sym["tvp"], sym["p"], sym["v"])
    exprs = {"measurement equations (_y)": y}
    if aux:
        exprs["aux expressions (_aux)"] = model._aux_expression_fun(
            sym["x"], sym["u"], sym["z"], sym["tvp"], sym["p"])
    for what, expr in exprs.items():
        for other in ("u", "tvp", "p"):
            if sym[other].numel() and ca.depends_on(expr, sym[other]):
                raise InvalidInputError(f"the do-mpc model's {what} depend on _{other}; a "
                                        "setnmpc measurement h(x) may depend on the state "
                                        "only", argument="model")


def from_dompc(model: Any, *, dt: float | None = None, method: str = "rk4",
               substeps: int = 4, aux: bool = False, name: str | None = None,
               integrator_options: Mapping[str, Any] | None = None) -> OdeModel:
    """A :class:`~setnmpc.Model` from a set-up ``do_mpc.model.Model``.

    Parameters
    ----------
    model : do_mpc.model.Model
        Continuous or discrete, after ``model.setup()``; SX or MX.
    dt : float, optional
        The sampling time; required for a continuous model (the interval
        :func:`~setnmpc.ode.from_ode` integrates over), recorded for a discrete one.
    method : {"rk4", "cvodes", "idas"}
        The discretization of a continuous model (see
        :func:`~setnmpc.ode.from_ode`); ignored for a discrete one.
    substeps : int
        RK4 steps per interval, ``>= 1``.
    aux : bool
        Also expose every auxiliary expression (``set_expression``) that depends
        on the state only as a measurement ``"aux:<name>"``.
    name : str, optional
        A label (default ``"dompc"``).
    integrator_options : mapping, optional
        Options of ``casadi.integrator`` for ``"cvodes"``/``"idas"``.

    Returns
    -------
    OdeModel
        States ``_x``, inputs ``_u``, noise ``_w``, systematic error
        ``d = vertcat(_tvp, _p)`` (``parameter_slice`` the ``_p`` part,
        ``parameter_names`` do-mpc's labels), measurements ``"y"`` and one per
        measurement name (module docstring).

    Raises
    ------
    MissingDependencyError
        If do-mpc is not installed (the ``dompc`` extra).
    InvalidTypeError
        If ``model`` is not a ``do_mpc.model.Model``, or ``aux`` not a bool.
    InvalidInputError
        If ``model`` is not set up, has algebraic states, its measurement
        equations read anything but the state, or ``dt`` is missing for a
        continuous model (and the errors of :func:`~setnmpc.ode.from_ode`).
    """
    do_mpc = require_optional("do_mpc", "dompc", "Model.from_dompc")
    if not isinstance(model, do_mpc.model.Model):  # type: ignore[attr-defined]
        raise InvalidTypeError(f"model must be a do_mpc.model.Model, got {type(model).__name__}",
                               argument="model")
    if not isinstance(aux, bool):
        raise InvalidTypeError(f"aux must be a bool, got {aux!r}", argument="aux")
    if not model.flags.get("setup", False):
        raise InvalidInputError("the do-mpc model is not set up: call model.setup() first",
                                argument="model")
    if model.n_z:
        raise InvalidInputError(f"the do-mpc model has {model.n_z} algebraic states (_z); "
                                "from_dompc supports ODE models only", argument="model")
    continuous = model.model_type == "continuous"
    if continuous and dt is None:
        raise InvalidInputError("dt is required for a continuous do-mpc model", argument="dt")
    step = float("nan") if dt is None else as_real(dt, "dt", minimum=0.0, strict=True)
    kind: Any = ca.MX if model.symvar_type == "MX" else ca.SX
    _check_measurements_in_x(model, kind, aux)
    x, u, w = (kind.sym(n, getattr(model, f"n_{n}")) for n in ("x", "u", "w"))
    tvp, p = kind.sym("tvp", model.n_tvp), kind.sym("p", model.n_p)
    zeros = {n: kind.zeros(getattr(model, f"n_{n}")) for n in ("u", "z", "tvp", "p", "v")}
    rhs = model._rhs_fun(x, u, zeros["z"], tvp, p, w)
    meas = _measurements(model, kind, x, zeros, aux)
    label = "dompc" if name is None else name
    names = _labels(model._p)
    if continuous:
        return from_ode(x, u, w, tvp, rhs, step, meas, p=p, method=method,
                        substeps=substeps, name=label, parameter_names=names,
                        integrator_options=integrator_options)
    discrete = OdeModel(x, u, w, ca.vertcat(tvp, p), rhs, meas, name=label)
    parameters = slice(model.n_tvp, model.n_tvp + model.n_p)
    return _describe(discrete, parameters, names, step, "discrete")


_CONSTRUCTORS["from_dompc"] = from_dompc
