"""Receding-horizon closed loop: a plant, a controller and a log, stepped together.

:func:`simulate` works for any :class:`Scenario`: the scenario supplies the model,
the plant (with its noise, systematic error and sensor schedule), the walls and
the safety distance; the controller is a registered name, a factory or an
object. Every controller of one seed sees the same disturbances (the plant draws
them from the seed), so a comparison is paired.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from formulations.moving import wall_at
from formulations.wall_base import Wall
from setnmpc import EstimateLostWarning, GaussianSet
from setnmpc.errors import InvalidInputError, InvalidTypeError
from setnmpc.validation import as_int

from ..distance import exact_distance_batch
from ._check import check_scenario
from ._controllers import make_controller
from ._log import ClosedLoopLog
from ._protocols import Controller, Scenario
from ._settings import ClosedLoopSettings


def resolve_scenario(scenario: object) -> Any:
    """A Scenario object from an object, a factory ``() -> Scenario``, a preset/file name
    or a :class:`CampaignScenario`.

    Raises
    ------
    UnknownNameError
        For a name that is neither registered nor an existing file.
    """
    from ._presets import CampaignScenario, load_scenario

    if isinstance(scenario, str):
        scenario = load_scenario(scenario)
    if isinstance(scenario, CampaignScenario):
        return scenario.build()
    if isinstance(scenario, type) or (callable(scenario) and not isinstance(scenario, Scenario)):
        return scenario()
    return scenario


def simulate(scenario: object, controller: object, seed: int,
             settings: ClosedLoopSettings | None = None) -> ClosedLoopLog:
    """Run one closed loop of ``controller`` on ``scenario`` with the disturbances of ``seed``.

    Each step ``k``: ``u_k = controller.act(k, z_k)``, ``x_{k+1} = plant.step(k, u_k)``,
    ``z_{k+1} = plant.measurements(k)``, then ``controller.observe(k + 1, z_{k+1})``
    (when the controller has it) so the logged estimate is the one at ``k + 1``.

    Parameters
    ----------
    scenario : Scenario, callable, str or CampaignScenario
        See ``resolve_scenario``; checked with :func:`check_scenario`.
    controller : str, callable or Controller
        A registered name, a factory ``(scenario, settings) -> Controller`` or a controller.
    seed : int
        Seed of the plant's disturbances (and the controller's ``reset``).
    settings : ClosedLoopSettings, optional
        Steps and controller options.

    Returns
    -------
    ClosedLoopLog

    Raises
    ------
    DimensionMismatch
        When the scenario's pieces disagree in dimension.
    UnknownNameError
        For an unregistered controller or scenario name.
    InvalidInputError
        For a ``seed`` that is not an integer ``>= 0`` or ``settings`` that are not
        :class:`ClosedLoopSettings` (an :class:`~setnmpc.InvalidTypeError`).
    """
    cfg = ClosedLoopSettings() if settings is None else settings
    if not isinstance(cfg, ClosedLoopSettings):
        raise InvalidTypeError("settings must be a ClosedLoopSettings, got "
                               f"{type(settings).__name__}", argument="settings")
    seed = as_int(seed, "seed", minimum=0)
    sc = resolve_scenario(scenario)
    plant = check_scenario(sc, cfg)
    ctrl = make_controller(controller, sc, cfg)
    x = plant.reset(seed, cfg.steps)
    ctrl.reset(seed)
    log = ClosedLoopLog(ctrl.name, seed, float(sc.safety_distance), str(sc.name),
                        tuple(int(i) for i in sc.position_indices), sc.heading_index)
    goal = getattr(sc, "goal", None)
    if goal is not None:
        log.goal = tuple(float(g) for g in np.asarray(goal, dtype=float).reshape(-1))
        log.goal_radius = float(getattr(sc, "goal_radius", 0.0))
    _log_state(log, sc, ctrl, x, 0)
    with warnings.catch_warnings():
        # the log records the event (log.estimate_lost); campaigns count it
        warnings.simplefilter("ignore", EstimateLostWarning)
        _run(log, sc, ctrl, plant, cfg)
    return log


def _run(log: ClosedLoopLog, sc: Any, ctrl: Controller, plant: Any,
         cfg: ClosedLoopSettings) -> None:
    measurements: dict[str, np.ndarray] = {}
    for k in range(cfg.steps):
        u = np.asarray(ctrl.act(k, measurements), dtype=float).reshape(-1)
        if u.shape != (sc.model.nu,):
            raise InvalidInputError(f"controller {ctrl.name!r} returned an input of shape "
                                    f"{u.shape}, "
                                    f"the model takes ({sc.model.nu},)", argument='controller')
        plan = getattr(ctrl, "last_plan", None)
        log.plan_seconds.append(float(getattr(ctrl, "plan_seconds", 0.0)))
        log.plan_stats.append(plan.stats if plan is not None else {})
        log.planned_sets.append(_state_part(plan.predicted, sc.model.nx)
                                if plan is not None else [])
        log.inputs.append(u)
        log.true_bias.append(plant.bias(k))
        x = plant.step(k, u)
        measurements = dict(plant.measurements(k))
        observe = getattr(ctrl, "observe", None)
        if observe is not None:
            observe(k + 1, measurements)
        if log.estimate_lost is None:
            log.estimate_lost = getattr(ctrl, "estimate_lost", None)
        if measurements:
            log.measured_steps.append(k + 1)
            prior = getattr(ctrl, "prior", None)
            posterior = getattr(ctrl, "estimate", None)
            if prior is not None:
                log.predicted_before_update.append(prior)
                if posterior is not None:
                    log.updated_after_measurement.append(posterior)
        _log_state(log, sc, ctrl, x, k + 1)
        if log.true_distances[-1] <= 0.0:
            log.crashed = True
            if cfg.stop_on_crash:
                break
        if log.estimate_lost is not None and cfg.stop_on_estimate_lost:
            break


def true_distance(wall: Wall, position: np.ndarray) -> tuple[float, np.ndarray]:
    """Distance of a point to ``wall`` and the unit normal from the wall towards it.

    A solve that stays inaccurate raises: a metric is never an inaccurate number.
    """
    k = position.size
    res = exact_distance_batch(position[None], np.zeros((1, k, k)), wall, strict=True)
    d = float(res.distances[0])
    gap = position - res.wall_points[0]
    norm = float(np.linalg.norm(gap))
    if norm > 0:
        return d, gap / norm
    unit = np.zeros(k)
    unit[-1] = 1.0
    return d, unit


def _log_state(log: ClosedLoopLog, scenario: Any, ctrl: Controller, x: np.ndarray,
               time: int) -> None:
    """Log the state at ``time``, its distance measured to the walls at that time."""
    idx = list(log.position_indices)
    pos = x[idx]
    d, normal = true_distance(wall_at(scenario.wall, time), pos)
    log.true_states.append(x.copy())
    log.true_distances.append(d)
    est: GaussianSet | None = getattr(ctrl, "estimate", None)
    if est is None:
        nan = np.full(x.size, np.nan)
        log.centers.append(nan)
        log.shapes.append(np.zeros((x.size, x.size)))
        log.covs.append(np.zeros((x.size, x.size)))
        log.normal_sigmas.append(0.0)
        log.contained.append(False)
    else:
        cov_pos = est.cov[np.ix_(idx, idx)]
        log.centers.append(est.center.copy())
        log.shapes.append(np.array(est.mean_set.shape))
        log.covs.append(np.array(est.cov))
        log.normal_sigmas.append(float(np.sqrt(normal @ cov_pos @ normal)))
        log.contained.append(bool(est.confidence_set(3.0).project(idx).contains(pos, tol=1e-9)))
    bias = getattr(ctrl, "bias_estimate", None)
    if bias is not None:
        center, half = bias()
        log.bias_estimates.append((np.atleast_1d(np.asarray(center, dtype=float)),
                                   np.atleast_1d(np.asarray(half, dtype=float))))


def _state_part(sets: list[GaussianSet], nx: int) -> list[GaussianSet]:
    """The planned sets projected onto ``x`` (a plan over error states predicts ``z``)."""
    out = []
    rows = np.arange(nx)
    for s in sets:
        if s.dim == nx:
            out.append(s)
        else:
            ms = s.mean_set
            out.append(GaussianSet._new(ms.center[rows], ms.shape[np.ix_(rows, rows)],
                                        s.cov[np.ix_(rows, rows)]))
    return out
