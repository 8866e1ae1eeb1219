"""Controllers: the receding-horizon max–min controller, the built-in ones, the registry.

A controller factory is ``factory(scenario, settings) -> Controller``.
:func:`register_controller` makes one available by name to :func:`simulate`,
:func:`run_campaign` and the ``setnmpc`` command. Five ship, each an estimator
and a planner (the :class:`~solvers.planning.DiscreteMaxMinPlanner` unless said
otherwise) with the scenario's reward, built from what the scenario offers
(``set_filter``, ``bias_ekf``, ``problem``, ``sensors``):

* ``"sets-of-densities"`` — the set-of-densities filter and the distance of the
  predicted mean sets (the paper's method);
* ``"ekf"`` — the bias-augmented EKF and the distance of the predicted means, the
  systematic error fixed at its estimate over the horizon (the paper's baseline);
* ``"ekf-margin"`` — the same EKF, the mean's distance shrunk by ``κ σ``
  (``κ = margin_kappa``), an honest stronger baseline;
* ``"multi-stage"`` — the same EKF and a robust multi-stage scenario tree
  (:class:`~solvers.planning.MultiStagePlanner`) over the systematic error branched
  to the centre and the ends of its bound (``{0, ±d_max}`` for a scalar bound), the
  branch means kept ``κ σ`` (``κ = multistage_kappa``) off the wall: what a do-mpc
  user builds;
* ``"ekf-offsets"`` — on a scenario with landmark survey error
  (``offset_ekf``): the EKF with each landmark's offset as two constant states
  (zero process noise, prior ``b²/3``), distances shrunk by ``κσ``
  (``κ = margin_kappa``): the navigation engineer's answer to a constant error.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from functools import partial
from typing import Any

import numpy as np

from formulations.planning import PlanningProblem, ScheduledMeasurement
from setnmpc import GaussianSet
from setnmpc.errors import InvalidInputError, InvalidTypeError
from setnmpc.validation import as_bool, as_int

from ..planning import DiscreteMaxMinPlanner, MultiStagePlanner, Plan, branch_values
from ._estimators import as_estimator
from ._protocols import Controller, Measurements
from ._registry import UnknownNameError as UnknownNameError
from ._registry import resolve
from ._settings import ClosedLoopSettings

ControllerFactory = Callable[[Any, ClosedLoopSettings], Controller]
"""``factory(scenario, settings) -> Controller``."""


class MaxMinController:
    """An estimator and a max–min planner stepped in receding horizon.

    Each :meth:`act` brings the estimate to the current time (predict with the last
    input, update with the new measurements), plans from it and returns the
    plan's first input.

    Parameters
    ----------
    name : str
        What logs and tables call the controller.
    estimator : callable
        ``estimator() -> Estimator`` (or a setnmpc filter); called at every :meth:`reset`.
    problem : PlanningProblem
        What the planner solves from each estimate.
    planner : callable, optional
        ``planner() -> object with solve(problem, state_set) -> Plan`` (default a
        :class:`~solvers.planning.DiscreteMaxMinPlanner`); called at every :meth:`reset`.
    sensors : sequence, optional
        The scenario's scheduled sensors (``name``, ``noise_cov``, ``measured_at(t)``).
    measurement_aware : bool
        Apply the sensors' updates to the predicted sets inside the horizon.
    carry_errors : bool
        Plan over the estimator's error states when it has constant or drifting errors
        (its ``error_models()``): the problem is given the error models instead of its
        per-step bias set and the planner the estimator's ``planning_state``, so a
        constant keeps its (learned) set and its correlation with ``x`` through the
        horizon (``formulations.error_states``). ``False``: the paper's planner,
        which re-draws the bias set at every predicted step.

    Raises
    ------
    TypeError
        If ``problem`` is not a :class:`~formulations.planning.PlanningProblem`,
        ``name`` is not a non-empty string, ``estimator`` (or ``planner``) is not
        callable, ``measurement_aware`` is not a bool, or ``estimator()`` returns no
        estimator (each an :class:`~setnmpc.InvalidTypeError` naming the argument).
    """

    def __init__(self, name: str, estimator: Callable[[], object], problem: PlanningProblem,
                 planner: Callable[[], Any] | None = None, sensors: Sequence[Any] = (),
                 measurement_aware: bool = False, carry_errors: bool = False) -> None:
        if not isinstance(problem, PlanningProblem):
            raise InvalidTypeError("problem must be a PlanningProblem, got "
                                   f"{type(problem).__name__}",
                                   argument='problem')
        if not isinstance(name, str) or not name:
            raise InvalidTypeError(f"name must be a non-empty string, got {name!r}",
                                   argument="name")
        for arg, factory in (("estimator", estimator), ("planner", planner)):
            if factory is not None and not callable(factory):
                raise InvalidTypeError(f"{arg} must be a callable that builds one, got "
                                       f"{type(factory).__name__}", argument=arg)
        measurement_aware = as_bool(measurement_aware, "measurement_aware")
        self.carry_errors = as_bool(carry_errors, "carry_errors")
        self.name = name
        self.problem = problem
        self._make_estimator = estimator
        self._make_planner = planner or DiscreteMaxMinPlanner
        self.sensors = tuple(sensors)
        self.measurement_aware = measurement_aware
        self.reset(0)

    def reset(self, seed: int) -> None:
        """A fresh estimator and planner, at time 0 with no pending input.

        Parameters
        ----------
        seed : int
            Unused: nothing here is random (checked: an integer ``>= 0``).

        Raises
        ------
        InvalidInputError
            If ``seed`` is not an integer ``>= 0`` (an
            :class:`~setnmpc.InvalidTypeError` for a non-integer).
        """
        as_int(seed, "seed", minimum=0)
        self.estimator = as_estimator(self._make_estimator())
        self.planner = self._make_planner()
        self._time = 0
        self._pending: np.ndarray | None = None
        self.prior: GaussianSet | None = None
        self.last_plan: Plan | None = None
        self.plan_seconds = 0.0

    @property
    def estimate(self) -> GaussianSet:
        """The estimate at the current time."""
        return self.estimator.estimate

    def bias_estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """The estimator's estimate of the systematic error.

        Returns
        -------
        center : numpy.ndarray, shape (nd,)
            ``d̂``.
        half_width : numpy.ndarray, shape (nd,)
            The estimator's half-width per component.
        """
        return self.estimator.bias_estimate()

    @property
    def estimate_lost(self) -> object:
        """The estimator's :class:`setnmpc.EstimateLost` event (``None``: none, or no limits)."""
        return getattr(self.estimator, "lost", None)

    def observe(self, step: int, measurements: Measurements) -> None:
        """Bring the estimate to time ``step``: predict with the last input, then update.

        Nothing happens when the estimate is already at ``step`` and no input is
        pending. ``prior`` becomes the estimate before the updates.

        Parameters
        ----------
        step : int
            The current time step ``k``.
        measurements : Measurements
            What was measured at time ``step``, by measurement name (may be empty).

        Raises
        ------
        InvalidInputError
            If ``step`` is not an integer ``>= 0`` or ``measurements`` not a mapping
            (an :class:`~setnmpc.InvalidTypeError`), or as the estimator's update.
        """
        step = as_int(step, "step", minimum=0)
        if not isinstance(measurements, Mapping):
            raise InvalidTypeError("measurements must map measurement names to values, got "
                                   f"{type(measurements).__name__}", argument="measurements")
        if step <= self._time and self._pending is None:
            return
        if self._pending is not None:
            self.estimator.predict(self._pending)
            self._pending = None
        self.prior = self.estimator.estimate
        for name, z in measurements.items():
            self.estimator.update(z, name)
        self._time = step

    def act(self, step: int, measurements: Measurements) -> np.ndarray:
        """Observe, plan from the estimate, return the plan's first input.

        The estimator may replace the problem's bias set
        (``planning_bias_set()``); a problem whose rewards change with time (moving
        walls) is planned at ``time = step``; with ``measurement_aware`` the sensors that
        measure within the horizon become the problem's scheduled measurements.
        ``last_plan`` and ``plan_seconds`` record the plan.

        Parameters
        ----------
        step : int
            The current time step ``k``.
        measurements : Measurements
            What was measured at time ``step``, by measurement name (may be empty).

        Returns
        -------
        numpy.ndarray, shape (nu,)
            The input to apply during step ``step`` (also applied in the next
            :meth:`observe`'s prediction).
        """
        self.observe(step, measurements)
        problem = self.problem
        changes: dict[str, object] = {}
        bias = getattr(self.estimator, "planning_bias_set", lambda: None)()
        errors = (getattr(self.estimator, "error_models", lambda: None)()
                  if self.carry_errors else None)
        if errors is not None:
            changes["bias_set"] = errors  # plan over the error states
        elif bias is not None:
            changes["bias_set"] = bias
        if problem.time_varying:
            changes["time"] = step  # moving walls: S_i is measured at time step + i
        if changes:
            problem = replace(problem, **changes)  # type: ignore[arg-type]
        if self.measurement_aware:
            sched = tuple(ScheduledMeasurement(j, s.name, s.noise_cov)
                          for j in range(1, problem.horizon + 1) for s in self.sensors
                          if s.measured_at(step + j))
            problem = replace(problem, measurements=sched)
        state = self.estimator.estimate
        if problem.error_states is not None:
            state = problem.error_states.planning_state(
                getattr(self.estimator, "augmented_state"))  # noqa: B009 (not in the protocol)
        t0 = time.perf_counter()
        plan = self.planner.solve(problem, state)
        self.plan_seconds = time.perf_counter() - t0
        self.last_plan = plan
        u = np.asarray(plan.inputs, dtype=float).reshape(problem.horizon, -1)[0]
        self._pending = u
        return u.copy()


def _planner(settings: ClosedLoopSettings, scenario: Any = None
             ) -> Callable[[], DiscreteMaxMinPlanner]:
    """The tree planner of the built-in controllers.

    A scenario may name further :class:`~solvers.DiscreteMaxMinPlanner` options in an
    optional ``planner_options`` mapping (the kernel a scenario's rewards run best
    on, say).
    """
    options = dict(getattr(scenario, "planner_options", None) or {})
    return lambda: DiscreteMaxMinPlanner(distance=settings.distance, **options)


def sets_of_densities(scenario: Any, settings: ClosedLoopSettings) -> MaxMinController:
    """The set-of-densities filter and the worst member of the predicted mean sets."""
    return MaxMinController(
        "sets-of-densities",
        lambda: scenario.set_filter(gain=settings.filter_gain, lam=settings.filter_gain_weight,
                                    inflate=settings.filter_inflate),
        scenario.problem(use="set", kappa=settings.set_kappa), _planner(settings, scenario),
        getattr(scenario, "sensors", ()), settings.measurement_aware,
        carry_errors=settings.plan_error_states)


def ekf(scenario: Any, settings: ClosedLoopSettings) -> MaxMinController:
    """The bias-augmented EKF and the predicted means."""
    return MaxMinController("ekf", scenario.bias_ekf, scenario.problem(use="mean", kappa=0.0),
                            _planner(settings, scenario), getattr(scenario, "sensors", ()),
                            settings.measurement_aware)


def ekf_margin(scenario: Any, settings: ClosedLoopSettings) -> MaxMinController:
    """The bias-augmented EKF and the predicted means, distances shrunk by ``κσ``."""
    return MaxMinController("ekf-margin", scenario.bias_ekf,
                            scenario.problem(use="mean", kappa=settings.margin_kappa),
                            _planner(settings, scenario), getattr(scenario, "sensors", ()),
                            settings.measurement_aware)


def ekf_offsets(scenario: Any, settings: ClosedLoopSettings) -> MaxMinController:
    """The EKF with the landmark offsets as constant states, distances shrunk by ``κσ``.

    Raises
    ------
    TypeError
        When the scenario has no ``offset_ekf`` (no landmark survey error to carry).
    """
    make = getattr(scenario, "offset_ekf", None)
    if not callable(make):
        raise InvalidTypeError(f"controller 'ekf-offsets' needs a scenario with landmark "
                               f"offsets (an offset_ekf() method); {type(scenario).__name__} "
                               "has none", argument='controller')
    make()  # refuses a scenario without survey error before any run
    return MaxMinController("ekf-offsets", make,
                            scenario.problem(use="mean", kappa=settings.margin_kappa),
                            _planner(settings, scenario), getattr(scenario, "sensors", ()),
                            settings.measurement_aware)


def multi_stage(scenario: Any, settings: ClosedLoopSettings) -> MaxMinController:
    """The bias-augmented EKF and a multi-stage tree over the branched bias bound."""
    branches = branch_values(scenario.bias_set)

    def planner() -> MultiStagePlanner:
        return MultiStagePlanner(branches, robust_horizon=settings.robust_horizon,
                                 aggregate=settings.multistage_aggregate,
                                 distance=settings.distance)

    return MaxMinController("multi-stage", scenario.bias_ekf,
                            scenario.problem(use="mean", kappa=settings.multistage_kappa),
                            planner, getattr(scenario, "sensors", ()),
                            settings.measurement_aware)


_REGISTRY: dict[str, ControllerFactory] = {
    "sets-of-densities": sets_of_densities, "ekf": ekf, "ekf-margin": ekf_margin,
    "multi-stage": multi_stage, "ekf-offsets": ekf_offsets}

CONTROLLERS = ("sets-of-densities", "ekf", "ekf-margin", "multi-stage")
"""The built-in controllers every scenario supports (``"ekf-offsets"`` needs landmark offsets)."""


def register_controller(name: str, factory: ControllerFactory, *,
                        replace: bool = False) -> ControllerFactory:
    """Make ``factory`` available as controller ``name``.

    Register at import time of the module that defines the factory, so that worker
    processes, which import it to unpickle a campaign task, know the name too.

    Parameters
    ----------
    name : str
        The name campaigns, settings and ``setnmpc --controller`` use.
    factory : callable
        ``(scenario, settings) -> Controller``.
    replace : bool
        Allow replacing a controller already registered under ``name``.

    Returns
    -------
    callable
        ``factory`` itself.

    Raises
    ------
    ValueError
        For an empty name, or a taken one without ``replace=True``.
    TypeError
        When ``factory`` is not callable.
    """
    if not isinstance(name, str) or not name:
        raise InvalidInputError(f"a controller name must be a non-empty string, got {name!r}")
    if not callable(factory):
        raise InvalidTypeError(f"factory must be callable, got {type(factory).__name__}",
                               argument='factory')
    if (name in _REGISTRY and not replace
            and _factory_key(_REGISTRY[name]) != _factory_key(factory)):
        raise InvalidInputError(f"controller {name!r} is already registered; pass replace=True",
                                argument='controller')
    _REGISTRY[name] = factory
    return factory


def _factory_key(factory: object) -> object:
    """What makes two factories the same: module and name (of a partial: also its arguments).

    A module run twice (a notebook cell, a worker importing the main script) defines
    new but equal function objects, and registering them again is no conflict.
    """
    if isinstance(factory, partial):
        return (_factory_key(factory.func), repr(factory.args), repr(factory.keywords))
    name = getattr(factory, "__qualname__", None)
    return factory if name is None or "<lambda>" in name else (factory.__module__, name)


def controller_names() -> tuple[str, ...]:
    """The registered controller names, built-in ones first.

    Returns
    -------
    tuple of str
        The names in the order they were registered.
    """
    return tuple(_REGISTRY)


def controller_factory(spec: object) -> ControllerFactory | Controller:
    """A registered name (or ``"module:function"``) resolved to its factory; a factory or
    a controller kept.

    A ``"module:function"`` resolves only to a registered controller factory of an
    already imported module (:mod:`solvers.experiments._registry`): a name in a file
    runs no code.

    Raises
    ------
    UnknownNameError
        For a name that is not registered (the message lists the known ones).
    UnregisteredReferenceError
        For a ``"module:function"`` that is not a registered controller factory.
    TypeError
        For anything else.
    """
    if isinstance(spec, Controller):
        return spec
    return resolve(spec, _REGISTRY, _REGISTRY.values(), kind="controller",
                   argument="controller")


def make_controller(spec: object, scenario: Any, settings: ClosedLoopSettings) -> Controller:
    """The controller ``spec`` names, builds (a factory) or is (a Controller object).

    Parameters
    ----------
    spec : str, callable or Controller
        A registered controller name or ``"module:function"``, a factory
        ``(scenario, settings) -> Controller``, or a controller itself.
    scenario : Scenario
        The scenario a factory builds the controller for.
    settings : ClosedLoopSettings
        The settings a factory reads (κ values, distance method, ...).

    Returns
    -------
    Controller
        The controller (a factory's, or ``spec`` itself).

    Raises
    ------
    UnknownNameError
        For a name that is not registered.
    TypeError
        When a factory returns something that is not a :class:`Controller`, or
        ``settings`` is not a :class:`ClosedLoopSettings` (``argument="settings"``).
    """
    if not isinstance(settings, ClosedLoopSettings):
        raise InvalidTypeError(f"settings must be a ClosedLoopSettings, got "
                               f"{type(settings).__name__}", argument="settings")
    made = controller_factory(spec)
    if not isinstance(made, Controller):
        made = made(scenario, settings)
        if not isinstance(made, Controller):
            raise InvalidTypeError(f"controller factory {spec!r} returned {type(made).__name__}, "
                                   "not a Controller (name, reset, act)", argument='controller')
    return made
