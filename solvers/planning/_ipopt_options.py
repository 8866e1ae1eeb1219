"""User options for IPOPT, checked once where a planner takes them.

IPOPT validates its options only when CasADi builds a solver, and reports a bad
one as a ``RuntimeError`` from C++ that often does not name it. A planner checks
what it is given up front: keys are strings, values a number or a string, and a
trial build of a one-variable NLP with the options accepts them. When the trial
fails, each option is tried alone to name the one IPOPT refuses (an unknown name,
a value of the wrong type, a string that is not one of the option's settings).
CasADi quietly truncates a float given to an integer option (``print_level=2.5``
runs as 2); such floats are refused, as :func:`setnmpc.validation.as_int` refuses
them, once a trial with a string value shows the option is an integer one.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from functools import cache
from typing import Any

import casadi as ca

from setnmpc.errors import InvalidInputError, InvalidTypeError

__all__ = ["CASADI_OPTIONS", "check_ipopt_options", "full_option_name"]

#: Keys that are options of CasADi's ``nlpsol`` itself, not of IPOPT (taken as they are).
CASADI_OPTIONS = ("print_time", "expand")

#: Options of every trial build: no output, one iteration at most.
_QUIET = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}


def full_option_name(key: str) -> str:
    """``key`` as ``nlpsol`` takes it: ``"ipopt.<key>"`` unless it has a prefix or is CasADi's."""
    return key if "." in key or key in CASADI_OPTIONS else f"ipopt.{key}"


def check_ipopt_options(options: object, argument: str = "ipopt_options") -> dict[str, object]:
    """Checked ``nlpsol`` options from a user's mapping (keys as :func:`full_option_name`).

    Parameters
    ----------
    options : mapping or None
        ``{name: value}``; names are IPOPT's (``"max_iter"``, ``"ipopt.max_iter"``)
        or CasADi's ``nlpsol`` options of :data:`CASADI_OPTIONS`.
    argument : str
        The argument's name in errors.

    Returns
    -------
    dict
        The options under their full names (empty for ``None``).

    Raises
    ------
    InvalidTypeError
        If ``options`` is not a mapping, a name is not a string, a value is not a
        bool, a number or a string, an IPOPT option is given a bool, an integer
        option a float, or IPOPT refuses a value's type.
    InvalidInputError
        If IPOPT knows no option of that name, or refuses the value (a setting
        that is not one of a string option's).
    """
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InvalidTypeError(f"{argument} must be a dict, got {type(options).__name__}",
                               argument=argument)
    out: dict[str, object] = {}
    for key, value in options.items():
        if not isinstance(key, str) or not key:
            raise InvalidTypeError(f"{argument} keys must be option names (strings), "
                                   f"got {key!r}", argument=argument)
        full = full_option_name(key)
        if not isinstance(value, (bool, int, float, str)):
            raise InvalidTypeError(f"{argument}[{key!r}] must be a number or a string, got "
                                   f"{type(value).__name__}", argument=argument)
        if isinstance(value, bool) and full.startswith("ipopt."):
            raise InvalidTypeError(f"{argument}[{key!r}]: IPOPT options take a number or a "
                                   f"string, not a bool ({value!r})", argument=argument)
        out[full] = value
    if not out:
        return out
    failure = _trial(tuple(sorted(out.items(), key=lambda kv: kv[0])))
    if failure is not None:
        for key, value in options.items():
            alone = _trial(((full_option_name(key), value),))
            if alone is not None:
                _refuse(argument, key, value, alone)
        raise InvalidInputError(f"{argument}: IPOPT refuses these options together: {failure}",
                                argument=argument)
    for key, value in options.items():
        full = full_option_name(key)
        if (isinstance(value, float) and full.startswith("ipopt.")
                and _option_type(full) == "integer"):
            raise InvalidTypeError(f"{argument}[{key!r}] is an integer option of IPOPT, got the "
                                   f"float {value!r}", argument=argument)
    return out


def _refuse(argument: str, key: str, value: object, reason: str) -> None:
    """Raise the error of one option IPOPT refuses alone."""
    if "No such IPOPT option" in reason or "Unknown option" in reason:
        raise InvalidInputError(f"{argument}[{key!r}]: IPOPT has no option {key!r} (see the "
                                "list of options in IPOPT's documentation)", argument=argument)
    for marker, kind in (("is_int()", "an integer"), ("is_double()", "a number"),
                         ("is_string()", "a string"), ("is_bool()", "True or False"),
                         ("OT_BOOL", "True or False")):
        if marker in reason:
            raise InvalidTypeError(f"{argument}[{key!r}] must be {kind}, got {value!r}",
                                   argument=argument)
    raise InvalidInputError(f"{argument}[{key!r}] = {value!r} is refused by IPOPT ({reason}); "
                            "IPOPT prints the option's valid settings", argument=argument)


@cache
def _trial(items: tuple[tuple[str, object], ...]) -> str | None:
    """Build a one-variable IPOPT solver with these options: ``None``, or why it failed."""
    x = ca.SX.sym("x")
    opts: dict[str, Any] = {**_QUIET, **dict(items)}
    try:
        ca.nlpsol("ipopt_options_check", "ipopt", {"x": x, "f": x * x}, opts)
    except RuntimeError as err:
        # CasADi's lines start with the C++ source position: ".../file.cpp:123: "
        lines = [re.sub(r"^\.\.\./\S+?:\d+: ", "", line.strip())
                 for line in str(err).splitlines() if line.strip()]
        return " ".join(lines[-2:]) if lines else "unknown error"
    return None


@cache
def _option_type(full: str) -> str | None:
    """``"integer"``, ``"number"``, ``"string"`` (IPOPT's types), from a trial with a string."""
    reason = _trial(((full, "?"),))
    if reason is None:
        return "string"
    if 'is_int()' in reason:
        return "integer"
    if 'is_double()' in reason:
        return "number"
    return None
