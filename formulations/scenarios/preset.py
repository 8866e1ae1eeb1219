"""Named experiment settings of the shipped scenarios, as plain data."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

from setnmpc.errors import InvalidTypeError

P = TypeVar("P")


def parameters_from(cls: type[P], overrides: Mapping[str, object], what: str) -> P:
    """``cls(**overrides)`` for a parameter dataclass, naming unknown keywords.

    Raises
    ------
    TypeError
        For a keyword that is not a field of ``cls`` (the message lists the known ones;
        ``argument`` is the first unknown keyword, in sorted order).
    """
    known = {f.name for f in fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise InvalidTypeError(f"unknown {what} parameter(s) {unknown}; known: {sorted(known)}",
                               argument=unknown[0])
    return cls(**overrides)


def integer_fields(params: object, minima: Mapping[str, int]) -> None:
    """Check the integer fields of a frozen parameter dataclass (numpy integers become ints).

    Raises
    ------
    InvalidInputError
        An :class:`~setnmpc.InvalidTypeError` for a field that is not an integer
        (a float or a bool included), an :class:`~setnmpc.InvalidInputError` for one
        below its minimum; ``argument`` is the field's name.
    """
    from setnmpc.validation import as_int

    for name, least in minima.items():
        object.__setattr__(params, name, as_int(getattr(params, name), name, minimum=least))


def check_options(options: Mapping[str, object], target: Callable[..., Any], what: str,
                  taken: tuple[str, ...] = ()) -> None:
    """Refuse keywords ``target`` does not take, before ``target(**options)`` runs.

    Parameters
    ----------
    options : mapping
        The keywords a scenario method forwards.
    target : callable
        The class or function they are forwarded to.
    what : str
        What the keywords are (for the message).
    taken : tuple of str
        Keywords of ``target`` the method sets itself (refused too).

    Raises
    ------
    TypeError
        An :class:`~setnmpc.InvalidTypeError` whose ``argument`` is the first unknown
        keyword (in sorted order); the message lists the known ones.
    """
    import inspect

    params = inspect.signature(target).parameters
    known = {n for n, p in params.items()
             if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)} - set(taken)
    unknown = sorted(set(options) - known)
    if unknown:
        own = [n for n in unknown if n in taken]
        why = (f"{own} are set by the scenario" if own == unknown
               else f"unknown {what} option(s) {unknown}")
        raise InvalidTypeError(f"{why}; the options are {sorted(known)}", argument=unknown[0])


@dataclass(frozen=True)
class ScenarioPreset:
    """A named experiment: a scenario factory, keyword overrides for it, run settings.

    :mod:`solvers.experiments` registers every entry of
    :data:`formulations.scenarios.PRESETS` under its key; a new preset is one entry.

    Attributes
    ----------
    factory : callable
        ``factory(**parameters) -> scenario`` (a :class:`WalkingRobot`, say).
    parameters : mapping
        Keyword overrides of the factory (radians for angles).
    simulation : mapping
        Fields of :class:`solvers.experiments.ClosedLoopSettings` (``steps``, ...).
    """

    factory: Callable[..., Any]
    parameters: Mapping[str, object] = field(default_factory=dict)
    simulation: Mapping[str, object] = field(default_factory=dict)
