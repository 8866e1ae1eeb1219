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
