"""Scenario presets of the closed-loop experiment, and scenario files in TOML.

A campaign scenario is data: a name, overrides of
:class:`formulations.scenarios.WalkingRobotParameters` and the
:class:`solvers.closed_loop.ClosedLoopSettings` of the runs. Two presets ship:

* ``paper`` — the defaults of the walking-robot scenario: ``d_max`` 0.2°/step,
  σ_v 1 cm, landmarks (0, 1), (1.5, 1), (3, 1) m, ``N = 3``, ``α = 2·10⁻³``, the
  graded penalty, a 20° heading cap, 300 steps;
* ``harsh`` — as ``paper`` with ``d_max`` 0.3°/step and σ_v 2 cm;
* ``long`` — as ``paper`` for 1,500 steps: the robot walks 12 m past the last
  landmark, so the ranges (still measured, from behind) carry less and less;
* ``long-mapped`` — as ``paper`` with landmarks every 3 m along 30 m of wall
  (x = 0, 3, …, 30 at y = 1) for 3,000 steps: the information never fades.

A TOML file names a base preset and overrides fields::

    name = "windy"            # optional; default: the file name without suffix
    base = "harsh"            # optional; "paper" (default) or "harsh"

    [scenario]                # WalkingRobotParameters fields
    bias_bound_deg = 0.25     # angles in radians, or in degrees with a _deg suffix
    landmarks = [[0.0, 1.0], [2.0, 1.0]]
    heading_cap_deg = false   # false: no heading cap

    [simulation]              # ClosedLoopSettings fields
    steps = 200
"""

from __future__ import annotations

import math
import sys
import types
import typing
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

from formulations.scenarios import Scenario, WalkingRobotParameters, paper_scenario

from .closed_loop import ClosedLoopSettings
from .planner_distance import distance_function

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

_DEG = math.pi / 180.0

#: Fields of :class:`WalkingRobotParameters` given in radians; ``<name>_deg`` gives degrees.
ANGLE_FIELDS = ("bias_bound", "sigma_heading", "initial_sigma_heading")


@dataclass(frozen=True)
class CampaignScenario:
    """A closed-loop scenario as data: parameter overrides and simulation settings."""

    name: str
    """What tables, file names and ``summary.json`` call the scenario."""
    parameters: dict[str, object] = field(default_factory=dict)
    """Overrides of :class:`~formulations.scenarios.WalkingRobotParameters` (radians)."""
    settings: ClosedLoopSettings = field(default_factory=ClosedLoopSettings)
    """How each run is simulated (steps, bias jumps, κ, ...)."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.settings, ClosedLoopSettings):
            raise TypeError("settings must be a ClosedLoopSettings, "
                            f"got {type(self.settings).__name__}")
        known = {f.name for f in fields(WalkingRobotParameters)}
        unknown = sorted(set(self.parameters) - known)
        if unknown:
            raise ValueError(f"unknown scenario parameter(s) {unknown}; known: {sorted(known)}")

    def build(self) -> Scenario:
        """The :class:`~formulations.scenarios.Scenario` these parameters describe."""
        return paper_scenario(**self.parameters)

    def with_steps(self, steps: int) -> CampaignScenario:
        """The same scenario with ``steps`` control steps per run."""
        return replace(self, settings=replace(self.settings, steps=steps))

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready record: ``name``, the full ``parameters`` and ``settings``."""
        return {"name": self.name,
                "parameters": _jsonable(asdict(self.build().parameters)),
                "settings": _jsonable(asdict(self.settings))}


def _jsonable(value: object) -> object:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_jsonable(v) for v in value]
    return value


PRESETS: dict[str, CampaignScenario] = {
    "paper": CampaignScenario(
        "paper",
        {"bias_bound": 0.2 * _DEG, "range_sigma": 0.01,
         "landmarks": ((0.0, 1.0), (1.5, 1.0), (3.0, 1.0)), "horizon": 3, "alpha": 2e-3,
         "penalty": "graded", "heading_cap_deg": 20.0},
        ClosedLoopSettings(steps=300)),
}
PRESETS["harsh"] = CampaignScenario(
    "harsh", {**PRESETS["paper"].parameters, "bias_bound": 0.3 * _DEG, "range_sigma": 0.02},
    PRESETS["paper"].settings)
PRESETS["long"] = CampaignScenario(
    "long", PRESETS["paper"].parameters, replace(PRESETS["paper"].settings, steps=1500))
PRESETS["long-mapped"] = CampaignScenario(
    "long-mapped",
    {**PRESETS["paper"].parameters,
     "landmarks": tuple((3.0 * i, 1.0) for i in range(11))},
    replace(PRESETS["paper"].settings, steps=3000))


def load_scenario(name_or_path: str | Path) -> CampaignScenario:
    """A preset by name (``"paper"``, ``"harsh"``) or a scenario from a TOML file.

    Parameters
    ----------
    name_or_path : str or Path
        A key of :data:`PRESETS`, or the path of a TOML file (see the module
        docstring for its tables).

    Returns
    -------
    CampaignScenario
        Validated: the scenario builds and its settings are consistent.

    Raises
    ------
    ValueError
        For an unknown preset or missing file, unparsable TOML, or a key that is
        unknown, has the wrong type or an invalid value — the message names the key.
    """
    if isinstance(name_or_path, str) and name_or_path in PRESETS:
        return PRESETS[name_or_path]
    path = Path(name_or_path)
    if not path.is_file():
        raise ValueError(f"scenario {str(name_or_path)!r} is neither a preset "
                         f"({', '.join(PRESETS)}) nor an existing file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"{path}: cannot read the scenario file: {exc}") from None
    try:
        return scenario_from_dict(data, default_name=path.stem)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def scenario_from_dict(data: dict[str, object], default_name: str = "custom"
                       ) -> CampaignScenario:
    """A :class:`CampaignScenario` from the parsed tables of a scenario file.

    Raises
    ------
    ValueError
        Naming the offending key (``[scenario] horizon: ...``).
    """
    unknown = sorted(set(data) - {"name", "base", "scenario", "simulation"})
    if unknown:
        raise ValueError(f"unknown top-level key(s) {unknown}; allowed: name, base, "
                         "[scenario], [simulation]")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise ValueError(f"name: expected a non-empty string, got {name!r}")
    base_name = data.get("base", "paper")
    if base_name not in PRESETS:
        raise ValueError(f"base: expected one of {list(PRESETS)}, got {base_name!r}")
    base = PRESETS[base_name]  # type: ignore[index]
    parameters = {**base.parameters, **_parameter_overrides(_table(data, "scenario"))}
    simulation = _overrides(_table(data, "simulation"), ClosedLoopSettings, "[simulation]")
    try:
        settings = replace(base.settings, **simulation)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"[simulation] {exc}") from None
    try:
        distance_function(settings.distance)
    except ValueError as exc:
        raise ValueError(f"[simulation] {exc}") from None
    result = CampaignScenario(name, parameters, settings)
    try:
        result.build()
    except (ValueError, TypeError) as exc:
        raise ValueError(f"[scenario] {exc}") from None
    return result


def _table(data: dict[str, object], key: str) -> dict[str, object]:
    table = data.get(key, {})
    if not isinstance(table, dict):
        raise ValueError(f"{key}: expected a table [{key}], got {table!r}")
    return table


def _parameter_overrides(table: dict[str, object]) -> dict[str, object]:
    """``[scenario]`` entries as WalkingRobotParameters keywords (degrees converted)."""
    table = dict(table)
    for angle in ANGLE_FIELDS:
        deg_key = f"{angle}_deg"
        if deg_key in table:
            if angle in table:
                raise ValueError(f"[scenario] {deg_key}: give {angle} (radians) or "
                                 f"{deg_key} (degrees), not both")
            value = _coerce(table.pop(deg_key), float, f"[scenario] {deg_key}")
            table[angle] = value * _DEG  # type: ignore[operator]
    return _overrides(table, WalkingRobotParameters, "[scenario]")


def _overrides(table: dict[str, object], cls: type, where: str) -> dict[str, object]:
    hints = typing.get_type_hints(cls)
    names = [f.name for f in fields(cls)]
    out = {}
    for key, value in table.items():
        if key not in names:
            extra = [f"{a}_deg" for a in ANGLE_FIELDS] if cls is WalkingRobotParameters else []
            raise ValueError(f"{where} {key}: unknown key; known: {sorted(names + extra)}")
        out[key] = _coerce(value, hints[key], f"{where} {key}")
    return out


def _describe(hint: object) -> str:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list, each item {_describe(args[0])}"
        return f"a list of {len(args)} numbers"
    if origin in (typing.Union, types.UnionType):
        return " or ".join([_describe(a) for a in args if a is not type(None)] + ["false"])
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    return {bool: "true or false", int: "an integer", float: "a number",
            str: "a string"}.get(hint, str(hint))  # type: ignore[call-overload]


def _coerce(value: object, hint: object, key: str) -> object:
    """``value`` as the field type ``hint`` (TOML lists become tuples), or ValueError."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    ok = True
    if origin in (typing.Union, types.UnionType) and type(None) in args:
        if value is False:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        try:
            return _coerce(value, inner, key)
        except ValueError:
            ok = False
    elif origin is tuple:
        variadic = len(args) == 2 and args[1] is Ellipsis
        ok = isinstance(value, list) and (variadic or len(value) == len(args))
        if ok:
            items = [args[0]] * len(value) if variadic else list(args)  # type: ignore[arg-type]
            return tuple(_coerce(v, h, f"{key}[{i}]")
                         for i, (v, h) in enumerate(zip(value, items, strict=True)))
    elif hint is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if ok:
            return float(value)  # type: ignore[arg-type]
    elif hint is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif hint in (bool, str):
        ok = isinstance(value, hint)  # type: ignore[arg-type]
    elif origin is typing.Literal:
        ok = value in args
    else:  # a field type without a check here: the dataclass validates the value
        return value
    if not ok:
        raise ValueError(f"{key}: expected {_describe(hint)}, got {value!r}")
    return value
