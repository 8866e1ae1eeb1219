"""Symbolic system models: CasADi dynamics and measurements, exact Jacobians, batched maps.

A :class:`Model` is defined once from CasADi symbols and expressions,

    x⁺ = a(x, u, w, d),        z_name = h_name(x)  (one or several sensors),

with state ``x``, input ``u``, stochastic noise ``w`` and systematic error ``d``.
From it the compiled functions for the values and the exact Jacobians
``∂a/∂x, ∂a/∂d, ∂a/∂w`` and ``∂h/∂x`` are derived once, together with mapped
(``Function.map``) versions that evaluate many points in one CasADi call.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .cache import Cache
from .errors import InvalidInputError, InvalidTypeError
from .validation import as_float_array, check_finite

#: Alternative constructors defined by modules that build on this one (``from_ode`` by
#: :mod:`setnmpc.ode`, ``from_dompc`` by :mod:`setnmpc.dompc`); they register here when
#: the package is imported, so ``model`` does not import them back (no import circle).
_CONSTRUCTORS: dict[str, Any] = {}

#: How many mapped functions (one per batch size) each compiled function keeps.
MAP_CACHE_SIZE = 32

#: Batch sizes up to this get a map of their own; larger ones are padded.
EXACT_SIZES = 64

_SYMBOL_NAMES = ("x", "u", "w", "d")
#: A CasADi SX or MX expression (a model's are all of one kind). casadi's stubs type
#: SX and MX apart, with no operation that takes either, hence ``Any``.
Symbolic = Any


def _symbol_kind(value: object, name: str) -> type:
    if isinstance(value, ca.SX):
        return ca.SX
    if isinstance(value, ca.MX):
        return ca.MX
    raise InvalidTypeError(f"{name} must be a CasADi SX or MX symbol, got {type(value).__name__}",
                           argument=name)


def _check_symbol(value: Any, name: str, kind: type) -> Symbolic:
    if value is None:
        return kind(0, 1)
    if _symbol_kind(value, name) is not kind:
        raise InvalidTypeError(f"{name} must be a {kind.__name__} symbol like x, got "
                               f"{type(value).__name__}", argument=name)
    if value.size2() != 1 and value.numel() > 0:
        raise InvalidInputError(f"{name} must be a column vector symbol, got shape {value.shape}",
                                argument=name)
    if not value.is_valid_input():
        raise InvalidInputError(f"{name} must be purely symbolic (e.g. {kind.__name__}.sym), "
                                "not an expression", argument=name)
    return value


def _check_expression(expr: Any, name: str, kind: type, rows: int | None) -> Symbolic:
    if isinstance(expr, (ca.SX, ca.MX)) and not isinstance(expr, kind):
        raise InvalidTypeError(f"{name} must be a {kind.__name__} expression like the symbols, "
                               f"got {type(expr).__name__}", argument=name)
    if not isinstance(expr, kind):
        try:
            expr = kind(expr)
        except (NotImplementedError, TypeError, RuntimeError) as err:
            raise InvalidTypeError(f"{name} must be a CasADi {kind.__name__} expression, "
                                   f"got {type(expr).__name__}", argument=name) from err
    if expr.size2() != 1:
        raise InvalidInputError(f"{name} must be a column vector expression, got shape "
                                f"{expr.shape}",
                                argument=name)
    if rows is not None and expr.size1() != rows:
        raise InvalidInputError(f"{name} must have {rows} rows (the state dimension), "
                                f"got {expr.size1()}", argument=name)
    return expr


def _function(fname: str, inputs: list, outputs: list, arg: str, out_names: Sequence[str],
              allowed: Sequence[str] = _SYMBOL_NAMES) -> ca.Function:
    """A CasADi function with inputs named ``allowed`` and outputs ``out_names``;
    ``ValueError`` naming the symbols it may not depend on."""
    names = (list(allowed), list(out_names))
    probe = ca.Function(fname, inputs, outputs, *names, {"allow_free": True})
    if probe.has_free():
        free = probe.free_sx() if probe.is_a("SXFunction") else probe.free_mx()
        depends = ", ".join(sorted({str(sym) for sym in free}))
        raise InvalidInputError(f"{arg} may depend on the model symbols {', '.join(allowed)} only; "
                                f"it depends on {depends}", argument=arg)
    return ca.Function(fname, inputs, outputs, *names)


def _one_point(method: str, batched: str, **values: object) -> None:
    """Refuse a matrix (a batch, an empty one included) where one point belongs."""
    for name, val in values.items():
        if val is not None and as_float_array(val, name).ndim > 1:
            raise InvalidInputError(f"{name} must be a vector for {method}(); use {batched}()",
                                    argument=name)


def padded_size(size: int) -> int:
    """The batch size a mapped call uses for ``size`` points (at most 25 % larger).

    Exact up to :data:`EXACT_SIZES`; above, rounded up to a multiple of
    ``2^(bit_length − 3)``, which leaves four sizes per power of two.
    """
    if size <= EXACT_SIZES:
        return size
    step = 1 << (size.bit_length() - 3)
    return -(-size // step) * step


class _Mapped:
    """A compiled function plus its mapped versions, cached per batch size (LRU).

    A mapped call writes straight into numpy arrays through ``Function.buffer``
    (about 4x faster at 5 000 points than ``call`` with its DM conversions). Points
    are rows: CasADi's column-major ``(dim, M)`` argument is numpy's C-ordered
    ``(M, dim)``, so no transpose is needed; outputs are dense (the functions are
    built with ``densify``). Inputs and outputs are addressed by the function's
    names. A lock makes the shared buffers safe across threads.

    Batch sizes above :data:`EXACT_SIZES` are padded (repeating the last point) up to
    the next multiple of an eighth-to-a-quarter of their power of two, so at most 25 %
    of the work is padding and a few maps per octave serve every size. Creating a
    map for a new size costs about three cached calls of that size
    (``benchmarks/bench_prediction.py``), so a planner whose level sizes vary from
    step to step would otherwise pay that almost every call.
    """

    __slots__ = ("function", "lock", "maps")

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self.maps: Cache[tuple] = Cache("model maps per batch size", MAP_CACHE_SIZE)
        self.lock = threading.Lock()

    def __call__(self, rows: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Evaluate at ``M`` points, every input by name (``(M, dim)`` rows); output
        ``name`` has shape ``(M, rows, cols)``."""
        fun = self.function
        ins = [rows[name] for name in fun.name_in()]
        size = ins[0].shape[0]
        padded = padded_size(size)
        outs = [np.empty((padded, fun.size2_out(i), fun.size1_out(i)))
                for i in range(fun.n_out())]
        if size > 0:
            if padded > size:
                ins = [np.concatenate([r, np.broadcast_to(r[-1:], (padded - size, r.shape[1]))])
                       for r in ins]
            args = [np.ascontiguousarray(r, dtype=float) for r in ins]
            with self.lock:
                self._evaluate(padded, args, outs)
        return {name: out[:size].transpose(0, 2, 1)
                for name, out in zip(fun.name_out(), outs, strict=True)}

    def _evaluate(self, size: int, args: list[np.ndarray], outs: list[np.ndarray]) -> None:
        # the buffer's arguments are the function's inputs in its own order
        buffer, evaluate = self.maps.get_or_build(
            size, lambda: self.function.map(size, "serial").buffer())
        for i, arg in enumerate(args):
            buffer.set_arg(i, arg.data)
        for i, out in enumerate(outs):
            buffer.set_res(i, out.data)
        evaluate()


class Model:
    """A discrete-time system ``x⁺ = a(x, u, w, d)`` with measurements ``z = h(x)``.

    Parameters
    ----------
    x, u, w, d : casadi.SX or casadi.MX
        Column-vector symbols of the state (``n``), input, stochastic noise and
        systematic error. All of one kind (SX or MX); ``w`` or ``d`` may be ``None``
        for a model without them.
    dynamics : casadi expression, shape (n, 1)
        ``a(x, u, w, d)``, depending on the declared symbols only.
    measurements : expression, sequence or mapping of expressions, optional
        Measurement functions ``h(x)`` (depending on ``x`` only). A mapping gives
        each sensor a name; a single expression is named ``"z"``, a sequence
        ``"z0", "z1", ...``.
    name : str
        A label for the model.
    p : casadi.SX or casadi.MX, optional
        Constant parameters of the measurements (a landmark's position error, a
        sensor offset), as deviations from their nominal value 0. Measurements may
        depend on ``x`` and ``p``; everything that does not carry parameters sees
        ``h(x, 0)``, and :class:`setnmpc.StructuredSetFilter` carries ``p`` with a
        :class:`setnmpc.Constant` bound. Constant errors of the dynamics are written
        as part of ``d`` with a :class:`setnmpc.Constant` error model.

    Raises
    ------
    TypeError
        If a symbol or expression is not CasADi, or SX and MX are mixed.
    ValueError
        On non-vector symbols, a dynamics expression whose size is not the state
        dimension, an expression depending on undeclared symbols, a measurement
        depending on anything but ``x``, or a measurement of no rows or an empty name.

    Notes
    -----
    Batched methods take points as rows (``(M, dim)`` arrays) and evaluate all of
    them in one mapped CasADi call. Models pickle: the compiled functions are
    serialized with ``casadi.Function.serialize`` and rebuilt on load.
    """

    def __init__(self, x: ca.SX | ca.MX, u: ca.SX | ca.MX, w: ca.SX | ca.MX | None,
                 d: ca.SX | ca.MX | None, dynamics: object, measurements: object = None,
                 name: str = "", *, p: ca.SX | ca.MX | None = None) -> None:
        if not isinstance(name, str):
            raise InvalidTypeError(f"name must be a str, got {type(name).__name__}",
                                   argument='name')
        kind = _symbol_kind(x, "x")
        syms = [_check_symbol(s, n, kind) for s, n in zip((x, u, w, d), _SYMBOL_NAMES, strict=True)]
        if syms[0].numel() == 0:
            raise InvalidInputError("x must have at least one element", argument='x')
        a = _check_expression(dynamics, "dynamics", kind, syms[0].size1())
        jac = [ca.jacobian(a, syms[0]), ca.jacobian(a, syms[3]), ca.jacobian(a, syms[2])]
        dense = [ca.densify(e) for e in (a, *jac)]
        dyn = _function("dynamics", syms, dense[:1], "dynamics", ("a",))
        dyn_jac = _function("dynamics_jacobians", syms, dense, "dynamics",
                            ("a", "a_x", "a_d", "a_w"))
        meas: dict[str, tuple[ca.Function, ca.Function]] = {}
        meas_p: dict[str, ca.Function] = {}
        par = None if p is None else _check_symbol(p, "p", kind)
        # CasADi function names must be identifiers; the user's names stay the keys
        for i, (key, expr) in enumerate(self._named_measurements(measurements).items()):
            label = f"measurements[{key!r}]"
            h = _check_expression(expr, label, kind, None)
            if h.size1() == 0:
                raise InvalidInputError(f"{label} measures nothing (an expression of 0 rows)",
                                        argument=label)
            if par is not None and par.numel():
                # h(x, p) for the structured filter; h(x, 0) for everything else
                outs_p = [ca.densify(h), ca.densify(ca.jacobian(h, syms[0])),
                          ca.densify(ca.jacobian(h, par))]
                meas_p[key] = _function(f"h{i}_parametric", [syms[0], par], outs_p, label,
                                        ("h", "h_x", "h_p"), ("x", "p"))
                h = ca.substitute(h, par, ca.DM.zeros(par.size1()))
            outs = [ca.densify(h), ca.densify(ca.jacobian(h, syms[0]))]
            meas[key] = (_function(f"h{i}", [syms[0]], outs[:1], label, ("h",), ("x",)),
                         _function(f"h{i}_jacobian", [syms[0]], outs, label, ("h", "h_x"),
                                   ("x",)))
        self._setup(name, dyn, dyn_jac, meas, meas_p, 0 if par is None else par.numel())

    @classmethod
    def from_ode(cls, *args: Any, **kwargs: Any) -> Model:
        """A discrete-time model integrated from a continuous ``ẋ = f(x, u, w, d, p)``.

        Parameters
        ----------
        *args, **kwargs
            Those of ``setnmpc.ode.from_ode``: ``x, u, w, d, rhs, dt,
            measurements=None, *, p=None, method="rk4", substeps=4, noise="held",
            name=None, ...``.

        Returns
        -------
        Model
            A :class:`setnmpc.OdeModel` (see ``setnmpc.ode.from_ode``).
        """
        return _CONSTRUCTORS["from_ode"](*args, **kwargs)

    @classmethod
    def from_dompc(cls, *args: Any, **kwargs: Any) -> Model:
        """A model from a set-up ``do_mpc.model.Model`` (do-mpc imported lazily).

        Parameters
        ----------
        *args, **kwargs
            Those of ``setnmpc.dompc.from_dompc``: ``model, *, dt=None, ...``.

        Returns
        -------
        Model
            A :class:`setnmpc.OdeModel` (see ``setnmpc.dompc.from_dompc``).
        """
        return _CONSTRUCTORS["from_dompc"](*args, **kwargs)

    @staticmethod
    def _named_measurements(measurements: object) -> dict[str, object]:
        if measurements is None:
            return {}
        if isinstance(measurements, Mapping):
            for key in measurements:
                if not isinstance(key, str):
                    raise InvalidTypeError("measurements keys must be str, got "
                                           f"{type(key).__name__}",
                                           argument='measurements')
                if not key:
                    raise InvalidInputError("measurements keys must be non-empty names",
                                            argument='measurements')
            return dict(measurements)
        if isinstance(measurements, (ca.SX, ca.MX)):
            return {"z": measurements}
        if isinstance(measurements, Sequence) and not isinstance(measurements, str):
            return {f"z{i}": expr for i, expr in enumerate(measurements)}
        raise InvalidTypeError("measurements must be a CasADi expression, a sequence or a mapping "
                               f"of them, got {type(measurements).__name__}",
                               argument='measurements')

    def _setup(self, name: str, dyn: ca.Function, dyn_jac: ca.Function,
               meas: dict[str, tuple[ca.Function, ca.Function]],
               meas_p: dict[str, ca.Function] | None = None, n_par: int = 0) -> None:
        self.name = name
        self._meas_p = {k: _Mapped(f) for k, f in (meas_p or {}).items()}
        self._n_par = n_par
        self._dyn = _Mapped(dyn)
        self._dyn_jac = _Mapped(dyn_jac)
        self._meas = {k: (_Mapped(h), _Mapped(hj)) for k, (h, hj) in meas.items()}
        self._dims = tuple(dyn.size1_in(i) for i in range(4))

    # --- pickling -------------------------------------------------------------
    def __reduce__(self) -> tuple:
        meas = {k: (h.function.serialize(), hj.function.serialize())
                for k, (h, hj) in self._meas.items()}
        meas_p = {k: f.function.serialize() for k, f in self._meas_p.items()}
        return (_rebuild, (self.name, self._dyn.function.serialize(),
                           self._dyn_jac.function.serialize(), meas, meas_p, self._n_par))

    # --- description ----------------------------------------------------------
    @property
    def nx(self) -> int:
        """State dimension ``n``."""
        return self._dims[0]

    @property
    def nu(self) -> int:
        """Input dimension."""
        return self._dims[1]

    @property
    def nw(self) -> int:
        """Stochastic-noise dimension."""
        return self._dims[2]

    @property
    def nd(self) -> int:
        """Systematic-error dimension."""
        return self._dims[3]

    @property
    def n_parameters(self) -> int:
        """Number of constant measurement parameters ``p`` (0 for a model without)."""
        return self._n_par

    def measure_parametric_batch(self, x: np.ndarray, p: np.ndarray, name: str
                                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``h_name(x, p)``, ``∂h/∂x`` and ``∂h/∂p`` at ``M`` checked rows ``(x, p)``.

        Parameters
        ----------
        x : numpy.ndarray, shape (M, n)
            States (finite; not checked: the structured filter's kernel).
        p : numpy.ndarray, shape (M, n_parameters)
            Parameter values.
        name : str
            The measurement.

        Returns
        -------
        values : numpy.ndarray, shape (M, k)
        jac_x : numpy.ndarray, shape (M, k, n)
        jac_p : numpy.ndarray, shape (M, k, n_parameters)
            A measurement that does not use ``p`` has ``jac_p = 0``.
        """
        key = self._check_name(name)
        if key not in self._meas_p:
            out = self._meas[key][1]({"x": x})
            values = out["h"]
            return values[:, :, 0], out["h_x"], np.zeros((x.shape[0], values.shape[1],
                                                          self._n_par))
        out = self._meas_p[key]({"x": x, "p": p})
        return out["h"][:, :, 0], out["h_x"], out["h_p"]

    @property
    def is_sx(self) -> bool:
        """Whether the model was built from SX (scalar) rather than MX symbols."""
        return self._dyn.function.is_a("SXFunction")

    @property
    def dynamics_function(self) -> ca.Function:
        """The CasADi ``Function`` ``(x, u, w, d) ↦ a`` (callable symbolically too)."""
        return self._dyn.function

    @property
    def measurement_names(self) -> tuple[str, ...]:
        """The names of the measurement functions."""
        return tuple(self._meas)

    def measurement_function(self, name: str) -> ca.Function:
        """The CasADi ``Function`` ``x ↦ h_name(x)``.

        Parameters
        ----------
        name : str
            One of :attr:`measurement_names`.

        Returns
        -------
        casadi.Function
            One input ``x`` (``n × 1``), one output ``h_name(x)`` (``k × 1``).

        Raises
        ------
        TypeError
            If ``name`` is not a str.
        ValueError
            If the model has no measurement ``name``.
        """
        return self._meas[self._check_name(name)][0].function

    def measurement_dim(self, name: str) -> int:
        """Number of components ``k`` of measurement ``name``.

        Parameters
        ----------
        name : str
            One of :attr:`measurement_names`.

        Returns
        -------
        int
            The length of ``h_name(x)``.

        Raises
        ------
        TypeError
            If ``name`` is not a str.
        ValueError
            If the model has no measurement ``name``.
        """
        return self._meas[self._check_name(name)][0].function.size1_out(0)

    def __repr__(self) -> str:
        kind = "SX" if self.is_sx else "MX"
        return (f"Model(name={self.name!r}, {kind}, nx={self.nx}, nu={self.nu}, nw={self.nw}, "
                f"nd={self.nd}, measurements={list(self._meas)})")

    # --- argument handling ------------------------------------------------------
    def _check_name(self, name: object) -> str:
        if not isinstance(name, str):
            raise InvalidTypeError(f"measurement name must be a str, got {type(name).__name__}",
                                   argument='name')
        if name not in self._meas:
            raise InvalidInputError(f"unknown measurement {name!r}; this model has "
                                    f"{list(self._meas) or 'none'}", argument='name')
        return name

    def _rows(self, value: ArrayLike | None, name: str, dim: int, count: int | None) -> np.ndarray:
        """Points as rows ``(M, dim)``; ``None`` is zeros, one vector is broadcast."""
        if value is None:
            return np.zeros((count or 1, dim))
        arr = check_finite(as_float_array(value, name), name)
        if arr.ndim == 0:
            arr = arr.reshape(1, 1)
        if arr.ndim == 1:
            arr = arr.reshape(1, -1) if arr.size == dim else arr.reshape(-1, 1)
        if arr.ndim != 2 or arr.shape[1] != dim:
            raise InvalidInputError(f"{name} must have shape (M, {dim}) or ({dim},), "
                                    f"got {np.shape(value)}", argument=name)
        if count is not None and arr.shape[0] not in (1, count):
            raise InvalidInputError(f"{name} must have 1 or {count} rows, got {arr.shape[0]}",
                                    argument=name)
        return arr

    def _points(self, x: ArrayLike, u: ArrayLike, w: ArrayLike | None, d: ArrayLike | None
                ) -> dict[str, np.ndarray]:
        """The checked rows of ``x, u, w, d`` by name, each broadcast to ``M`` rows."""
        xs = self._rows(x, "x", self.nx, None)
        count = xs.shape[0]
        rest = zip((u, w, d), _SYMBOL_NAMES[1:], self._dims[1:], strict=True)
        rows = {"x": xs} | {n: self._rows(v, n, dim, count) for v, n, dim in rest}
        return {n: np.broadcast_to(r, (count, r.shape[1])) for n, r in rows.items()}

    # --- evaluation -------------------------------------------------------------
    def step(self, x: ArrayLike, u: ArrayLike, w: ArrayLike | None = None,
             d: ArrayLike | None = None) -> np.ndarray:
        """One step ``a(x, u, w, d)`` for a single point.

        Parameters
        ----------
        x : array_like, shape (n,)
            The state.
        u : array_like, shape (nu,)
            The input.
        w : array_like, shape (nw,), optional
            The stochastic noise; zero when omitted.
        d : array_like, shape (nd,), optional
            The systematic error; zero when omitted.

        Returns
        -------
        numpy.ndarray, shape (n,)
            The successor state ``x⁺``.

        Raises
        ------
        TypeError
            If an argument is not an array of numbers.
        ValueError
            If an argument is not finite or its shape does not match the model
            (a matrix argument: use :meth:`step_batch`).
        """
        _one_point("step", "step_batch", x=x, u=u, w=w, d=d)
        return self.step_batch(x, u, w, d)[0]

    def step_batch(self, x: ArrayLike, u: ArrayLike, w: ArrayLike | None = None,
                   d: ArrayLike | None = None) -> np.ndarray:
        """``a`` at ``M`` points in one mapped call: rows in, rows out.

        Parameters
        ----------
        x : array_like, shape (M, n) or (n,)
            The states, one per row (a vector is one point).
        u : array_like, shape (M, nu) or (nu,)
            The inputs, one per row or one vector for every point.
        w : array_like, shape (M, nw) or (nw,), optional
            The stochastic noise, likewise; zero when omitted.
        d : array_like, shape (M, nd) or (nd,), optional
            The systematic error, likewise; zero when omitted.

        Returns
        -------
        numpy.ndarray, shape (M, n)
            The successor states, one per row.

        Raises
        ------
        TypeError
            If an argument is not an array of numbers.
        ValueError
            If an argument is not finite or its shape does not match the model.
        """
        return self._dyn(self._points(x, u, w, d))["a"][:, :, 0]

    def jacobians(self, x: ArrayLike, u: ArrayLike, w: ArrayLike | None = None,
                  d: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact Jacobians ``(∂a/∂x, ∂a/∂d, ∂a/∂w)`` at one point.

        Parameters
        ----------
        x : array_like, shape (n,)
            The state.
        u : array_like, shape (nu,)
            The input.
        w : array_like, shape (nw,), optional
            The stochastic noise; zero when omitted.
        d : array_like, shape (nd,), optional
            The systematic error; zero when omitted.

        Returns
        -------
        a_x : numpy.ndarray, shape (n, n)
            ``∂a/∂x``.
        a_d : numpy.ndarray, shape (n, nd)
            ``∂a/∂d``.
        a_w : numpy.ndarray, shape (n, nw)
            ``∂a/∂w``.

        Raises
        ------
        TypeError
            If an argument is not an array of numbers.
        ValueError
            If an argument is not finite or its shape does not match the model.
        """
        _one_point("jacobians", "evaluate_batch", x=x, u=u, w=w, d=d)
        _, a_x, a_d, a_w = self.evaluate_batch(x, u, w, d)
        return a_x[0], a_d[0], a_w[0]

    def evaluate_batch(self, x: ArrayLike, u: ArrayLike, w: ArrayLike | None = None,
                       d: ArrayLike | None = None
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Values and exact Jacobians at ``M`` points in one mapped call.

        Parameters
        ----------
        x : array_like, shape (M, n) or (n,)
            The states, one per row (a vector is one point).
        u : array_like, shape (M, nu) or (nu,)
            The inputs, one per row or one vector for every point.
        w : array_like, shape (M, nw) or (nw,), optional
            The stochastic noise, likewise; zero when omitted.
        d : array_like, shape (M, nd) or (nd,), optional
            The systematic error, likewise; zero when omitted.

        Returns
        -------
        values : numpy.ndarray, shape (M, n)
            ``a(x, u, w, d)`` at each point.
        a_x : numpy.ndarray, shape (M, n, n)
            ``∂a/∂x`` at each point.
        a_d : numpy.ndarray, shape (M, n, nd)
            ``∂a/∂d`` at each point.
        a_w : numpy.ndarray, shape (M, n, nw)
            ``∂a/∂w`` at each point.

        Raises
        ------
        TypeError
            If an argument is not an array of numbers.
        ValueError
            If an argument is not finite or its shape does not match the model.
        """
        out = self._dyn_jac(self._points(x, u, w, d))
        return out["a"][:, :, 0], out["a_x"], out["a_d"], out["a_w"]

    def measure(self, x: ArrayLike, name: str | None = None) -> np.ndarray:
        """``h_name(x)`` for one state.

        Parameters
        ----------
        x : array_like, shape (n,)
            The state.
        name : str, optional
            The measurement; may be omitted when the model has exactly one.

        Returns
        -------
        numpy.ndarray, shape (k,)
            The noise-free measurement.

        Raises
        ------
        TypeError
            If ``x`` is not an array of numbers or ``name`` not a str.
        ValueError
            If ``x`` is not a finite vector of length ``n``, ``name`` is unknown, or
            ``name`` is omitted and the model has not exactly one measurement.
        """
        _one_point("measure", "measure_batch", x=x)
        return self.measure_batch(x, name)[0][0]

    def measure_batch(self, x: ArrayLike, name: str | None = None
                      ) -> tuple[np.ndarray, np.ndarray]:
        """``h_name`` and its exact Jacobian ``∂h/∂x`` at ``M`` states in one mapped call.

        Parameters
        ----------
        x : array_like, shape (M, n) or (n,)
            The states, one per row (a vector is one state).
        name : str, optional
            The measurement; may be omitted when the model has exactly one.

        Returns
        -------
        values : numpy.ndarray, shape (M, k)
            ``h_name`` at each state.
        jacobians : numpy.ndarray, shape (M, k, n)
            ``∂h/∂x`` at each state.

        Raises
        ------
        TypeError
            If ``x`` is not an array of numbers or ``name`` not a str.
        ValueError
            If ``x`` is not finite or of the wrong width, ``name`` is unknown, or
            ``name`` is omitted and the model has not exactly one measurement.
        """
        if name is None:
            if len(self._meas) != 1:
                raise InvalidInputError(f"name is required: this model has measurements "
                                        f"{list(self._meas) or 'none'}", argument='name')
            name = next(iter(self._meas))
        _, h_jac = self._meas[self._check_name(name)]
        xs = self._rows(x, "x", self.nx, None)
        out = h_jac({"x": xs})
        return out["h"][:, :, 0], out["h_x"]


def _rebuild(name: str, dyn: str, dyn_jac: str, meas: dict[str, tuple[str, str]],
             meas_p: dict[str, str] | None = None, n_par: int = 0) -> Model:
    """Unpickle a :class:`Model` from serialized CasADi functions."""
    model = Model.__new__(Model)
    load = ca.Function.deserialize
    model._setup(name, load(dyn), load(dyn_jac),
                 {k: (load(h), load(hj)) for k, (h, hj) in meas.items()},
                 {k: load(f) for k, f in (meas_p or {}).items()}, n_par)
    return model
