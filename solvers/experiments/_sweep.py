"""Sweep specifications: each controller family along its conservatism knobs.

A sweep maps a registered controller name to a grid of
:class:`~solvers.experiments.ClosedLoopSettings` fields (its *knobs*)::

    [sets-of-densities]
    set_kappa = [0, 1, 2, 3]          # the first knob: the curve's parameter
    filter_gain = ["kalman", "combined"]   # further knobs: one curve per value

    [ekf-margin]
    margin_kappa = [0, 1, 2, 3, 4]

Every point of a family's grid (the Cartesian product of its knobs) is one
campaign of that controller with those settings, on the same seeds and so the same
disturbances as every other point. A family may instead list several grids (a TOML
array of tables), when the product of one would run points nobody needs; its points
are the union of theirs, and every grid names the same knobs in the same order::

    [[sets-of-densities]]
    set_kappa = [2.0, 2.5, 3.0]
    filter_gain = ["kalman"]

    [[sets-of-densities]]
    set_kappa = [3.0, 3.5]
    filter_gain = ["combined"]
"""

from __future__ import annotations

import itertools
import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path

from setnmpc.errors import InvalidInputError

from ._controllers import controller_factory
from ._settings import ClosedLoopSettings

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: The frontier grids of the built-in controllers.
DEFAULT_SWEEP: dict[str, dict[str, list[object]]] = {
    "sets-of-densities": {"set_kappa": [0.0, 0.5, 1.0, 2.0, 2.5, 3.0],
                          "filter_gain": ["kalman", "combined"]},
    "ekf-margin": {"margin_kappa": [0.0, 1.0, 2.0, 3.0, 3.5, 4.0]},
    "multi-stage": {"multistage_kappa": [0.0, 1.0, 2.0, 3.0, 3.5, 4.0]},
}

#: Settings that are not conservatism knobs (they change the experiment itself).
NOT_KNOBS = ("steps", "bias_jump_min", "bias_jump_max", "stop_on_crash",
             "stop_on_estimate_lost")


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep: a controller and the settings it runs with."""

    controller: str
    """The registered controller name."""
    knobs: tuple[tuple[str, object], ...]
    """``(knob, value)`` pairs, the curve's knob first."""

    @property
    def curve(self) -> str:
        """The curve the point lies on: the controller and its further knobs' values."""
        rest = ", ".join(f"{k}={v}" for k, v in self.knobs[1:])
        return f"{self.controller} ({rest})" if rest else self.controller

    @property
    def slug(self) -> str:
        """A folder name: ``controller/knob=value,knob=value``."""
        parts = ",".join(f"{k}={v}" for k, v in self.knobs)
        return f"{self.controller}/{re.sub(r'[^A-Za-z0-9_.=,-]', '_', parts)}"

    def settings(self, base: ClosedLoopSettings) -> ClosedLoopSettings:
        """``base`` with this point's knobs set."""
        return replace(base, **dict(self.knobs))  # type: ignore[arg-type]


def sweep_points(spec: Mapping[str, object],
                 base: ClosedLoopSettings | None = None) -> list[SweepPoint]:
    """The points of a sweep, checked before anything runs.

    Parameters
    ----------
    spec : mapping
        Family -> one grid (knob -> values) or a list of grids; a family's points
        are the union of its grids' Cartesian products, in order.
    base : ClosedLoopSettings, optional
        The settings every point changes its knobs of.

    Raises
    ------
    ValueError
        Naming the family or knob: an unknown controller, an unknown knob (one
        that is not a :class:`ClosedLoopSettings` field, or one that changes the
        experiment rather than the controller), an empty grid or family, grids of
        one family naming different knobs, a point listed twice, or a value the
        settings refuse.
    """
    base = ClosedLoopSettings() if base is None else base
    if not isinstance(spec, Mapping) or not spec:
        raise InvalidInputError("a sweep needs at least one controller family")
    known = [f.name for f in fields(ClosedLoopSettings) if f.name not in NOT_KNOBS]
    points: list[SweepPoint] = []
    for family, grids in spec.items():
        try:
            controller_factory(family)
        except ValueError as exc:
            raise InvalidInputError(f"sweep family {family!r}: {exc}", argument='sweep') from None
        listed = grids if isinstance(grids, (list, tuple)) else [grids]
        if not listed:
            raise InvalidInputError(f"sweep family {family!r} has no knobs", argument='sweep')
        checked = [_checked_grid(family, grid, known) for grid in listed]
        for grid in checked:
            if list(grid) != list(checked[0]):
                raise InvalidInputError(
                    f"sweep family {family!r}: every grid must name the same knobs in the "
                    f"same order; got {list(checked[0])} and {list(grid)}", argument='sweep')
            points += _grid_points(family, grid, base)
    slugs = [p.slug for p in points]
    if len(set(slugs)) != len(slugs):
        raise InvalidInputError("the sweep repeats a point (a knob lists a value twice, or "
                                "two grids of a family share a point)", argument='sweep')
    return points


def _checked_grid(family: str, grid: object, known: list[str]
                  ) -> Mapping[str, Sequence[object]]:
    """One grid of ``family`` (knob -> values), each knob checked to be known and to
    have values."""
    if not isinstance(grid, Mapping) or not grid:
        raise InvalidInputError(f"sweep family {family!r} has no knobs", argument='sweep')
    for knob, values in grid.items():
        if knob not in known:
            raise InvalidInputError(f"sweep family {family!r}: unknown knob {knob!r}; "
                                    f"knobs: {', '.join(known)}", argument='sweep')
        if not isinstance(values, (list, tuple)) or len(values) == 0:
            raise InvalidInputError(f"sweep family {family!r}: knob {knob!r} has an empty grid",
                                    argument='sweep')
    return grid


def _grid_points(family: str, grid: Mapping[str, Sequence[object]],
                 base: ClosedLoopSettings) -> list[SweepPoint]:
    """The Cartesian product of one checked grid, each point's settings built once."""
    names = list(grid)
    points = []
    for combo in itertools.product(*(grid[k] for k in names)):
        point = SweepPoint(family, tuple(zip(names, combo, strict=True)))
        try:
            point.settings(base)
        except (ValueError, TypeError) as exc:
            raise InvalidInputError(f"sweep family {family!r}: {exc}",
                                    argument='sweep') from None
        points.append(point)
    return points


def load_sweep(path: str | Path) -> dict[str, dict[str, list[object]]]:
    """A sweep specification from a TOML file (see the module docstring).

    Raises
    ------
    ValueError
        For an unreadable file (the checks of :func:`sweep_points` come later).
    """
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InvalidInputError(f"{path}: cannot read the sweep file: {exc}") from None
    return data
