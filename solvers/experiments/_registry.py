"""One resolution of what a name means: a registered name, a ``module:function``, a callable.

Controllers (:func:`~solvers.experiments.register_controller`) and scenarios
(:func:`~solvers.experiments.register_scenario`) are both looked up here.
A scenario file, a sweep file and a results folder (``campaign.json``) are data:
the ``"module:function"`` references they hold resolve only to a function that

* lives in a module that is *already imported* — the user imported it (``--import
  MODULE`` on the command line, ``import MODULE`` in Python); nothing is imported
  here, so a module named only in a file never runs; and
* was *registered* (a registered scenario's factory, a registered controller).

Anything else — ``"os:system"``, a function of an imported module that nobody
registered — is refused with :class:`UnregisteredReferenceError` before it is
called, imported or anything is written. A callable handed over in Python is the
caller's own object and is kept as it is.
"""

from __future__ import annotations

import importlib
import inspect
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from setnmpc.errors import InvalidInputError, InvalidTypeError


class UnknownNameError(InvalidInputError):
    """A controller or scenario name that is not registered.

    Parameters
    ----------
    kind : str
        ``"controller"`` or ``"scenario"``.
    name : str
        The name asked for.
    known : sequence of str
        The registered names (listed in the message).
    detail : str
        Why the name did not resolve, added to the message in parentheses.

    Attributes
    ----------
    kind, name : str
    known : tuple of str
    """

    def __init__(self, kind: str, name: object, known: Sequence[str], detail: str = "") -> None:
        self.kind, self.name, self.known = kind, name, tuple(known)
        why = f" ({detail})" if detail else ""
        super().__init__(f"unknown {kind} {name!r}{why}; known: {', '.join(self.known)}",
                         argument=kind)


class UnregisteredReferenceError(InvalidInputError):
    """A ``"module:function"`` that does not name a registered function of an imported module.

    Raised before the module is imported or the function called: files are data.

    Attributes
    ----------
    reference : str
        The reference refused.
    """

    def __init__(self, message: str, reference: str, argument: str) -> None:
        self.reference = reference
        super().__init__(message, argument=argument)


def is_reference(spec: object) -> bool:
    """Whether ``spec`` has the form ``"module:function"`` (one colon, not a TOML path)."""
    return isinstance(spec, str) and spec.count(":") == 1 and not spec.endswith(".toml")


def resolve_reference(reference: str, trusted: Iterable[object], *, kind: str,
                      argument: str) -> Callable[..., Any]:
    """The registered function ``"module:function"`` names, without importing anything.

    Parameters
    ----------
    reference : str
        ``"module:function"`` (``function`` may be dotted: ``"module:Class.method"``).
    trusted : iterable
        The registered objects: callables, or reference strings registered as such
        (a registered string may import its module: the user registered it in Python).
    kind : str
        ``"scenario factory"`` or ``"controller"``, for the messages.
    argument : str
        The argument named by the errors.

    Returns
    -------
    callable
        The registered function.

    Raises
    ------
    UnregisteredReferenceError
        When the module is not imported or the function is not registered.
    InvalidInputError
        For a malformed reference, or an imported module without that function.
    """
    if not isinstance(reference, str) or reference.count(":") != 1:
        raise InvalidInputError(f"{argument} must be a function or 'module:function', got "
                                f"{reference!r}", argument=argument)
    module_name, attr = reference.split(":")
    if not module_name or not attr:
        raise InvalidInputError(f"{argument} {reference!r}: expected 'module:function'",
                                argument=argument)
    trusted = tuple(trusted)
    module = sys.modules.get(module_name)
    if module is None and reference in trusted:
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            raise InvalidInputError(f"{argument} {reference!r}: cannot import {module_name!r} "
                                    f"({exc})", argument=argument) from None
    if module is None:
        raise UnregisteredReferenceError(
            f"{argument} {reference!r}: module {module_name!r} is not imported, and a file may "
            f"only name a {kind} registered by a module you imported yourself "
            f"(--import {module_name} on the command line, 'import {module_name}' in Python); "
            "nothing was imported or run", reference, argument)
    target: Any = module
    for part in attr.split("."):
        # getattr_static: no module __getattr__ or descriptor runs while looking
        target = inspect.getattr_static(target, part, None)
        if isinstance(target, (staticmethod, classmethod)):
            target = target.__func__
    if not callable(target):
        raise InvalidInputError(f"{argument} {reference!r}: {module_name} has no function "
                                f"{attr!r}", argument=argument)
    if not any(target is t or reference == t for t in trusted):
        raise UnregisteredReferenceError(
            f"{argument} {reference!r} is not a registered {kind} (register it with "
            f"register_{kind.split()[0]}() in the module that defines it); nothing was run",
            reference, argument)
    return target


def resolve(spec: object, names: Mapping[str, Any], trusted: Iterable[object], *, kind: str,
            argument: str) -> Any:
    """A registered name, a ``"module:function"`` or a callable, resolved.

    Parameters
    ----------
    spec : str or callable
        What to resolve.
    names : mapping
        The registry: name to its entry.
    trusted : iterable
        The registered functions ``"module:function"`` may name
        (:func:`resolve_reference`).
    kind, argument : str
        For the messages.

    Returns
    -------
    object
        The registry entry, the resolved function, or ``spec`` itself when callable.

    Raises
    ------
    UnknownNameError
        For a name that is neither registered nor a reference.
    UnregisteredReferenceError
        For a reference to an unregistered function (:func:`resolve_reference`).
    InvalidTypeError
        For anything else.
    """
    if isinstance(spec, str):
        if spec in names:
            return names[spec]
        if is_reference(spec):
            return resolve_reference(spec, trusted, kind=kind, argument=argument)
        raise UnknownNameError(kind.split()[0], spec, tuple(names))
    if callable(spec):
        return spec
    raise InvalidTypeError(f"a {kind} must be a registered name, 'module:function' or a "
                           f"callable, got {type(spec).__name__}", argument=argument)
