"""Campaign scenarios: presets, the scenario registry and scenario files in TOML.

A campaign scenario (:class:`CampaignScenario`) is data: a name, a *factory*
that builds the experiment :class:`~solvers.experiments.Scenario`, keyword
overrides for it, and the :class:`~solvers.experiments.ClosedLoopSettings` of the
runs. The factory is a function or a ``"module:function"`` reference to a
*registered* factory of an *imported* module (:mod:`solvers.experiments._registry`):
a scenario file or a ``campaign.json`` is data and never imports or runs code the
user did not import. A campaign hands the worker processes the factory itself,
which they import by reference to build the scenario (on a Dask cluster the module
must be importable on every worker: install it there, or
``client.upload_file("my_scenarios.py")``).

Registered scenarios (:func:`register_scenario`; :func:`scenario_names`): every
:data:`formulations.scenarios.PRESETS` entry (the walking robot's ``paper``,
``harsh``, ``landmark-bias``, ``switching``, ``adversarial``, ``long`` and
``long-mapped``; the unicycle's ``corridor``); a shipped preset is one entry there, a
user's one ``register_scenario(CampaignScenario("long", {...}, settings, factory))``.

A TOML file names a base scenario and overrides fields, or names a factory::

    name = "windy"            # optional; default: the file name without suffix
    base = "harsh"            # optional; a registered scenario (default: DEFAULT_PRESET)
    factory = "mypkg.scenarios:make"   # optional: a factory registered by a module the
                              # user imported (``--import mypkg.scenarios``); else refused

    [scenario]                # keyword arguments of the factory
    bias_bound_deg = 0.25     # angle fields in radians, or in degrees with a _deg suffix
    landmarks = [[0.0, 1.0], [2.0, 1.0]]

    [simulation]              # ClosedLoopSettings fields
    steps = 200

A factory that has a ``parameter_type`` attribute (a dataclass of its keyword
parameters) gets its ``[scenario]`` keys and types checked against it, and its
``angle_fields`` accept the ``_deg`` suffix.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from functools import partial
from pathlib import Path
from typing import Any

from formulations.scenarios import DEFAULT_PRESET, ScenarioPreset
from formulations.scenarios import PRESETS as SHIPPED
from setnmpc.errors import InvalidInputError, InvalidTypeError

from ..distance import distance_function
from ._check import check_scenario
from ._coerce import overrides, parameter_overrides, table_of
from ._registry import (
    UnknownNameError,
    UnregisteredReferenceError,
    is_reference,
    resolve_reference,
)
from ._settings import ClosedLoopSettings

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ScenarioFactory = Callable[..., Any]
"""``factory(**parameters) -> Scenario``."""


def resolve_factory(factory: str | ScenarioFactory) -> ScenarioFactory:
    """The registered scenario factory a ``"module:function"`` reference names.

    Nothing is imported: the module must be imported already (by the user) and the
    function be the factory of a registered scenario (:func:`register_scenario`), so
    a reference read from a file or a results folder runs no code the user did not
    import (:mod:`solvers.experiments._registry`). A callable is returned as is.

    Raises
    ------
    UnregisteredReferenceError
        For a module that is not imported, or a function that is not registered.
    InvalidInputError
        For a malformed reference or a missing function.
    """
    if callable(factory):
        return factory
    if not isinstance(factory, str) or factory.count(":") != 1:
        raise InvalidInputError(f"factory must be a function or 'module:function', got {factory!r}",
                                argument='factory')
    return resolve_reference(factory, _trusted_factories(), kind="scenario factory",
                             argument="factory")


#: ``"module:function"`` strings registered as scenario factories from Python.
_TRUSTED_REFERENCES: set[str] = set()


def _trusted_factories() -> list[object]:
    """The factories of the registered scenarios (and the references registered as such)."""
    return [*(sc.factory for sc in PRESETS.values()), *_TRUSTED_REFERENCES]


def factory_reference(factory: str | ScenarioFactory) -> str:
    """``"module:function"`` of a factory (what ``campaign.json`` records).

    A scenario object given as such (:func:`given_scenario`) is recorded by its
    class: ``"module:Class()"``.
    """
    if isinstance(factory, str):
        return factory
    if isinstance(factory, partial) and factory.func is _given:
        cls = type(factory.args[0])
        return f"{cls.__module__}:{cls.__qualname__}()"
    return f"{factory.__module__}:{factory.__qualname__}"


def _given(scenario: Any) -> Any:
    return scenario


def given_scenario(scenario: Any) -> ScenarioFactory:
    """A factory that returns ``scenario`` itself (picklable when ``scenario`` is)."""
    return partial(_given, scenario)


def _parameter_type(factory: str | ScenarioFactory) -> type | None:
    ptype = getattr(resolve_factory(factory), "parameter_type", None)
    return ptype if isinstance(ptype, type) and dataclasses.is_dataclass(ptype) else None


@dataclass(frozen=True)
class CampaignScenario:
    """A closed-loop scenario as data: factory, parameter overrides, simulation settings.

    Raises
    ------
    ValueError
        For an empty ``name``, or a parameter the factory's ``parameter_type`` does
        not have (also for a ``"module:function"`` factory that does not resolve).
    TypeError
        If ``settings`` is not a :class:`ClosedLoopSettings`.
    """

    name: str
    """What tables, file names and ``summary.json`` call the scenario."""
    parameters: dict[str, object] = field(default_factory=dict)
    """Keyword overrides of the factory (radians for angles)."""
    settings: ClosedLoopSettings = field(default_factory=ClosedLoopSettings)
    """How each run is simulated (steps, bias jumps, κ, ...)."""
    factory: str | ScenarioFactory = SHIPPED[DEFAULT_PRESET].factory
    """``factory(**parameters) -> Scenario``, or its ``"module:function"`` (default: the
    factory of :data:`formulations.scenarios.DEFAULT_PRESET`)."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InvalidInputError(f"name must be a non-empty string, got {self.name!r}",
                                    argument='name')
        if not isinstance(self.settings, ClosedLoopSettings):
            raise InvalidTypeError("settings must be a ClosedLoopSettings, "
                                   f"got {type(self.settings).__name__}", argument='settings')
        ptype = _parameter_type(self.factory)
        if ptype is not None:
            known = {f.name for f in fields(ptype)}
            unknown = sorted(set(self.parameters) - known)
            if unknown:
                raise InvalidInputError(f"unknown scenario parameter(s) {unknown}; "
                                        f"known: {sorted(known)}")

    def build(self) -> Any:
        """The experiment scenario: ``factory(**parameters)``.

        Returns
        -------
        Scenario
            What the factory returns (a new object on every call).

        Raises
        ------
        ValueError
            For a ``"module:function"`` factory that does not resolve; the factory's
            own errors pass through.
        """
        return resolve_factory(self.factory)(**self.parameters)

    def check(self) -> Any:
        """Build the scenario and check its dimensions (:func:`check_scenario`).

        Returns
        -------
        Scenario
            The scenario :meth:`build` returned.

        Raises
        ------
        TypeError
            When the scenario or its plant lacks a member of its protocol.
        DimensionMismatch
            When the scenario's pieces disagree in dimension (a ``ValueError``).
        """
        scenario = self.build()
        check_scenario(scenario, self.settings)
        return scenario

    def with_steps(self, steps: int) -> CampaignScenario:
        """The same scenario with ``steps`` control steps per run.

        Parameters
        ----------
        steps : int
            Control steps per run.

        Returns
        -------
        CampaignScenario
            A copy whose settings have ``steps`` replaced.
        """
        return replace(self, settings=replace(self.settings, steps=steps))

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready record of the scenario (what ``campaign.json`` stores).

        The scenario is built to read its full parameters.

        Returns
        -------
        dict
            ``name``; ``factory`` as ``"module:function"``; ``parameters``, every
            field of the built scenario's parameter dataclass when it has one (else
            the overrides); ``settings``, every field of the settings. Tuples
            become lists.
        """
        built = getattr(self.build(), "parameters", None)
        params = (asdict(built) if dataclasses.is_dataclass(built) and not isinstance(built, type)
                  else dict(self.parameters))
        return {"name": self.name, "factory": factory_reference(self.factory),
                "parameters": _jsonable(params), "settings": _jsonable(asdict(self.settings))}


def _jsonable(value: object) -> object:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_jsonable(v) for v in value]
    return value


def from_preset(name: str, preset: ScenarioPreset) -> CampaignScenario:
    """The campaign scenario of a :class:`~formulations.scenarios.ScenarioPreset`."""
    return CampaignScenario(name, dict(preset.parameters),
                            ClosedLoopSettings(**preset.simulation),  # type: ignore[arg-type]
                            preset.factory)


#: The registered scenarios by name: the shipped presets first.
PRESETS: dict[str, CampaignScenario] = {name: from_preset(name, preset)
                                        for name, preset in SHIPPED.items()}


def register_scenario(scenario: CampaignScenario | ScenarioFactory | str, name: str | None = None,
                      *, replace: bool = False) -> CampaignScenario:
    """Make a scenario available by name to :func:`load_scenario`, campaigns and the CLI.

    Parameters
    ----------
    scenario : CampaignScenario, callable or str
        A campaign scenario, or a factory ``(**parameters) -> Scenario`` (or its
        ``"module:function"``) run with default settings.
    name : str, optional
        The name (default: the campaign scenario's, or the factory's ``__name__``).
    replace : bool
        Allow replacing a registered name.

    Returns
    -------
    CampaignScenario
        What was registered.

    Raises
    ------
    ValueError
        For a taken name without ``replace``.
    """
    if isinstance(scenario, str):
        if not is_reference(scenario):
            raise InvalidInputError(f"scenario must be a CampaignScenario, a factory or "
                                    f"'module:function', got {scenario!r}", argument="scenario")
        _TRUSTED_REFERENCES.add(scenario)  # registered from Python: the user's own choice
    if not isinstance(scenario, CampaignScenario):
        label = name or (scenario.rsplit(":", 1)[-1] if isinstance(scenario, str)
                         else scenario.__name__)
        scenario = CampaignScenario(label, {}, ClosedLoopSettings(), scenario)
    key = name or scenario.name
    if key in PRESETS and not replace and PRESETS[key] != scenario:
        raise InvalidInputError(f"scenario {key!r} is already registered; pass replace=True",
                                argument='scenario')
    PRESETS[key] = scenario
    return scenario


def scenario_names() -> tuple[str, ...]:
    """The registered scenario names.

    Returns
    -------
    tuple of str
        The shipped presets first, then the names registered since.
    """
    return tuple(PRESETS)


def load_scenario(name_or_path: str | Path) -> CampaignScenario:
    """A registered scenario, a ``"module:function"`` factory, or a scenario from a TOML file.

    A TOML file or a ``"module:function"`` may name only a factory registered by a
    module that is already imported (``resolve_factory``); nothing is imported
    here, so a file naming ``"os:system"`` is refused before anything runs.

    Parameters
    ----------
    name_or_path : str or Path
        A registered scenario name (:func:`scenario_names`), a ``"module:function"``
        factory ``(**parameters) -> Scenario``, or the path of a TOML scenario file
        (the module docstring of ``solvers.experiments._presets`` has its keys).

    Returns
    -------
    CampaignScenario
        Validated: the scenario builds and its settings are consistent.

    Raises
    ------
    UnknownNameError
        For a name that is neither registered nor an existing file (a ValueError
        listing the registered names).
    ValueError
        For unparsable TOML, or a key that is unknown, has the wrong type or an
        invalid value — the message names the key.
    """
    if isinstance(name_or_path, str) and name_or_path in PRESETS:
        return PRESETS[name_or_path]
    if not isinstance(name_or_path, (str, Path)):
        raise InvalidTypeError("name_or_path must be a scenario name, a 'module:function' "
                               f"or a TOML path, got {type(name_or_path).__name__}",
                               argument="name_or_path")
    path = Path(name_or_path)
    if not path.is_file():
        if isinstance(name_or_path, str) and is_reference(name_or_path):
            return _validated(CampaignScenario(name_or_path.rsplit(":", 1)[-1], {},
                                               ClosedLoopSettings(), name_or_path))
        raise UnknownNameError("scenario", str(name_or_path), scenario_names(),
                               "neither registered nor an existing file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InvalidInputError(f"{path}: cannot read the scenario file: {exc}") from None
    try:
        return scenario_from_dict(data, default_name=path.stem)
    except UnregisteredReferenceError as exc:
        raise UnregisteredReferenceError(f"{path}: {exc}", exc.reference, "factory") from None
    except ValueError as exc:
        raise _keyed(f"{path}: ", exc) from None


def scenario_from_dict(data: dict[str, object], default_name: str = "custom"
                       ) -> CampaignScenario:
    """A :class:`CampaignScenario` from the parsed tables of a scenario file.

    Raises
    ------
    ValueError
        Naming the offending key (``[scenario] horizon: ...``).
    """
    unknown = sorted(set(data) - {"name", "base", "factory", "scenario", "simulation"})
    if unknown:
        raise InvalidInputError(f"unknown top-level key(s) {unknown}; allowed: name, base, "
                                "factory, "
                                "[scenario], [simulation]")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise InvalidInputError(f"name: expected a non-empty string, got {name!r}")
    factory_ref = data.get("factory")
    base_name = data.get("base", DEFAULT_PRESET if factory_ref is None else None)
    if base_name is not None and base_name not in PRESETS:
        raise InvalidInputError(f"base: expected one of {list(PRESETS)}, got {base_name!r}")
    base = PRESETS[base_name] if base_name is not None else None
    if factory_ref is not None:
        try:
            factory: Any = resolve_factory(factory_ref)  # type: ignore[arg-type]
        except UnregisteredReferenceError:
            raise
        except ValueError as exc:
            raise InvalidInputError(f"factory: {exc}", argument="factory") from None
        factory = factory_ref
    else:
        factory = base.factory  # type: ignore[union-attr]
    base_params = base.parameters if base is not None and base.factory == factory else {}
    ptype = _parameter_type(factory)
    parameters = {**base_params, **parameter_overrides(table_of(data, "scenario"), ptype)}
    simulation: dict[str, Any] = overrides(table_of(data, "simulation"), ClosedLoopSettings,
                                           "[simulation]")
    try:
        settings = replace(base.settings if base is not None else ClosedLoopSettings(),
                           **simulation)
    except (ValueError, TypeError) as exc:
        raise _keyed("[simulation] ", exc) from None
    try:
        distance_function(settings.distance)
    except ValueError as exc:
        raise _keyed("[simulation] ", exc) from None
    return _validated(CampaignScenario(name, parameters, settings, factory))


def _validated(scenario: CampaignScenario) -> CampaignScenario:
    try:
        scenario.check()
    except (ValueError, TypeError) as exc:
        raise _keyed("[scenario] ", exc) from None
    return scenario


def _keyed(prefix: str, exc: Exception) -> InvalidInputError:
    """``exc`` said again with where it comes from; its ``argument`` (and a TypeError) kept."""
    kind = InvalidTypeError if isinstance(exc, TypeError) else InvalidInputError
    return kind(f"{prefix}{exc}", argument=getattr(exc, "argument", None))
