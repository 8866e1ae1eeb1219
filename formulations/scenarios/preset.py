"""Named experiment settings of the shipped scenarios, as plain data."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class ScenarioPreset:
    """A named experiment: a scenario factory, keyword overrides for it, run settings.

    :mod:`solvers.experiments` registers every entry of
    :data:`formulations.scenarios.PRESETS` under its key; a new preset is one entry.

    Attributes
    ----------
    factory : callable
        ``factory(**parameters) -> Scenario``.
    parameters : mapping
        Keyword overrides of the factory (radians for angles).
    simulation : mapping
        Fields of :class:`solvers.experiments.ClosedLoopSettings` (``steps``, ...).
    """

    factory: Callable[..., Any]
    parameters: Mapping[str, object] = field(default_factory=dict)
    simulation: Mapping[str, object] = field(default_factory=dict)
