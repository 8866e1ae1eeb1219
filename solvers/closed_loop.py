"""Receding-horizon closed loop: a true plant, an estimator and a planner, stepped together.

The plant is the walking robot with its real noise and a piecewise-constant
systematic steering error that jumps at random times; ranges to the landmarks are
measured every ``measurement_period``-th step. Every controller of one run sees
the same disturbances (drawn once from the seed), so the comparison is paired.

Controllers (:data:`CONTROLLERS`):

* ``"sets-of-densities"`` — :class:`setnmpc.SetOfDensitiesFilter` + the exact
  distance of the predicted mean sets (the paper's method);
* ``"ekf"`` — :class:`setnmpc.BiasAugmentedEKF` + the distance of the predicted
  means, the bias fixed at its estimate over the horizon (the paper's baseline);
* ``"ekf-margin"`` — the same EKF, the mean's distance shrunk by ``κ σ`` along the
  wall normal (``κ = margin_kappa``), an honest stronger baseline.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from formulations.planning import ScheduledMeasurement
from formulations.scenarios import Scenario
from setnmpc import (
    BiasAugmentedEKF,
    Ellipsoid,
    EstimateLost,
    EstimateLostWarning,
    GaussianSet,
    SetOfDensitiesFilter,
)

from .discrete import DiscreteMaxMinPlanner, Plan
from .distance import exact_distance_batch

CONTROLLERS = ("sets-of-densities", "ekf", "ekf-margin")


@dataclass(frozen=True)
class ClosedLoopSettings:
    """How a closed-loop run is simulated."""

    steps: int = 300
    """Number of control steps."""
    bias_jump_min: int = 40
    """Fewest steps between two jumps of the true steering bias."""
    bias_jump_max: int = 120
    """Most steps between two jumps of the true steering bias."""
    margin_kappa: float = 3.0
    """``κ`` of the ``ekf-margin`` controller."""
    set_kappa: float = 2.0
    """Stochastic margin of the sets-of-densities controller: its mean sets are
    enlarged by the κ-σ ellipse of the covariance (0 = the paper's reward). With the
    combined gain the mean set is tight and the covariance carries more of the
    uncertainty, so the reward must see it (``docs/filter_stability.md``)."""
    distance: str = "auto"
    """Distance method inside the planner (any exact or approximate method)."""
    measurement_aware: bool = False
    """Apply the scheduled range updates to the predicted sets inside the horizon."""
    stop_on_crash: bool = True
    """End a run when the true position reaches the wall."""
    stop_on_estimate_lost: bool = True
    """Halt the robot (end the run) when the set-of-densities filter reports
    :class:`setnmpc.EstimateLost`: its sets no longer mean anything, and a robot that
    no longer knows where it is stops. The EKF controllers cannot tell."""
    filter_gain: str = "combined"
    """Gain of the set-of-densities filter: ``"combined"`` (minimises ``C' + λ X'``,
    keeps the mean set small; default) or ``"kalman"`` (the paper's)."""
    filter_gain_weight: float = 1.0
    """``λ`` of the combined gain."""
    filter_inflate: bool = True
    """Inflate the filter's mean set by the fit residuals (keeps it an enclosure)."""

    def __post_init__(self) -> None:
        if not isinstance(self.steps, int) or self.steps < 1:
            raise ValueError(f"steps must be an integer >= 1, got {self.steps!r}")
        if not (isinstance(self.bias_jump_min, int) and isinstance(self.bias_jump_max, int)
                and 1 <= self.bias_jump_min <= self.bias_jump_max):
            raise ValueError("bias_jump_min and bias_jump_max must be integers with "
                             f"1 <= min <= max, got {self.bias_jump_min!r}, {self.bias_jump_max!r}")
        for name in ("margin_kappa", "set_kappa"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.filter_gain not in ("kalman", "combined"):
            raise ValueError(f"filter_gain must be 'kalman' or 'combined', "
                             f"got {self.filter_gain!r}")


@dataclass(frozen=True)
class Disturbances:
    """Everything random in one run, drawn once so every controller sees the same."""

    initial_state: np.ndarray
    """True start state, a draw from the initial set of densities."""
    bias: np.ndarray
    """``(steps,)`` the true steering bias per step (piecewise constant)."""
    process_noise: np.ndarray
    """``(steps, nw)`` the plant's noise ``w_k``."""
    measurement_noise: np.ndarray
    """``(steps, nz)`` the range noise ``v_k``."""

    @classmethod
    def draw(cls, scenario: Scenario, settings: ClosedLoopSettings, seed: int) -> Disturbances:
        """Draw a run's disturbances from ``seed`` (independent of the controller)."""
        rng = np.random.default_rng(seed)
        steps = settings.steps
        init = scenario.initial_set.sample(1, rng)[0]
        bound = float(np.sqrt(scenario.bias_set.shape[0, 0]))
        bias = np.empty(steps)
        k = 0
        while k < steps:
            length = int(rng.integers(settings.bias_jump_min, settings.bias_jump_max + 1))
            bias[k:k + length] = scenario.bias_set.center[0] + rng.uniform(-bound, bound)
            k += length
        nw = scenario.model.nw
        w = rng.multivariate_normal(np.zeros(nw), scenario.noise_cov, size=steps)
        nz = len(scenario.measurement_noise_cov)
        v = rng.multivariate_normal(np.zeros(nz), scenario.measurement_noise_cov, size=steps)
        return cls(init, bias, w, v)


class _Controller:
    """An estimator and a planner with the reward of one controller."""

    def __init__(self, name: str, scenario: Scenario, settings: ClosedLoopSettings) -> None:
        if name not in CONTROLLERS:
            raise ValueError(f"controller must be one of {CONTROLLERS}, got {name!r}")
        self.name = name
        self.scenario = scenario
        self.settings = settings
        sc = scenario
        if name == "sets-of-densities":
            self.filter = sc.set_filter(gain=settings.filter_gain,
                                        lam=settings.filter_gain_weight,
                                        inflate=settings.filter_inflate)
            self.problem = sc.problem(use="set", kappa=settings.set_kappa)
        else:
            # The EKF's prior is the true start distribution's moments: a uniform mean
            # in the 2-D initial set has covariance X₀/4; a uniform bias d_max²/3.
            prior_cov = sc.initial_set.cov + sc.initial_set.mean_set.shape / 4.0
            bias_var = float(sc.bias_set.shape[0, 0]) / 3.0
            self.filter = BiasAugmentedEKF(
                sc.model, sc.initial_set.center, prior_cov, sc.noise_cov, sc.bias_set.center,
                [[bias_var]], sc.ekf_bias_sigma, sc.measurement_noise_cov)
            kappa = settings.margin_kappa if name == "ekf-margin" else 0.0
            self.problem = sc.problem(use="mean", kappa=kappa)
        self.planner = DiscreteMaxMinPlanner(distance=settings.distance)

    def estimate(self) -> GaussianSet:
        """The current estimate as a set of densities (a point mean set for the EKF)."""
        if isinstance(self.filter, SetOfDensitiesFilter):
            return self.filter.state
        return self.filter.as_gaussian_set()

    def bias_estimate(self) -> tuple[float, float]:
        """``(d̂, half-width)``: the EKF's mean ± 3σ, or the set method's bound."""
        if isinstance(self.filter, SetOfDensitiesFilter):
            b = self.scenario.bias_set
            return float(b.center[0]), float(np.sqrt(b.shape[0, 0]))
        return float(self.filter.bias_mean[0]), 3.0 * float(np.sqrt(self.filter.cov[-1, -1]))

    def plan(self, step: int) -> Plan:
        """Plan from the current estimate at time ``step``."""
        problem = self.problem
        if isinstance(self.filter, BiasAugmentedEKF):
            problem = replace(problem, bias_set=Ellipsoid.point(self.filter.bias_mean))
        if self.settings.measurement_aware:
            period = self.scenario.measurement_period
            sched = tuple(ScheduledMeasurement(j, "ranges", self.scenario.measurement_noise_cov)
                          for j in range(1, problem.horizon + 1) if (step + j) % period == 0)
            problem = replace(problem, measurements=sched)
        return self.planner.solve(problem, self.estimate())


@dataclass
class ClosedLoopLog:
    """Everything one closed-loop run produced, step by step.

    Arrays are indexed by time ``k = 0..K`` (states, estimates) or ``k = 0..K−1``
    (inputs, plans); ``K`` is the number of steps run (fewer than asked after a crash).
    """

    controller: str
    seed: int
    safety_distance: float
    true_states: list[np.ndarray] = field(default_factory=list)
    centers: list[np.ndarray] = field(default_factory=list)
    shapes: list[np.ndarray] = field(default_factory=list)
    covs: list[np.ndarray] = field(default_factory=list)
    inputs: list[float] = field(default_factory=list)
    true_distances: list[float] = field(default_factory=list)
    normal_sigmas: list[float] = field(default_factory=list)
    contained: list[bool] = field(default_factory=list)
    true_bias: list[float] = field(default_factory=list)
    bias_estimates: list[tuple[float, float]] = field(default_factory=list)
    plan_seconds: list[float] = field(default_factory=list)
    plan_stats: list[dict] = field(default_factory=list)
    planned_sets: list[list[GaussianSet]] = field(default_factory=list)
    measured_steps: list[int] = field(default_factory=list)
    predicted_before_update: list[GaussianSet] = field(default_factory=list)
    crashed: bool = False
    estimate_lost: EstimateLost | None = None
    """The set-of-densities filter's :class:`setnmpc.EstimateLost` event, if any."""

    def metrics(self) -> dict[str, float | int | bool]:
        """Per-run metrics (see :func:`run_metrics`)."""
        from .closed_loop_metrics import run_metrics

        return run_metrics(self)


def _true_distance(scenario: Scenario, position: np.ndarray) -> tuple[float, np.ndarray]:
    """Distance of the true position to the wall, and the unit normal towards it."""
    res = exact_distance_batch(position[None], np.zeros((1, 2, 2)), scenario.wall)
    d = float(res.distances[0])
    gap = position - res.wall_points[0]
    norm = float(np.linalg.norm(gap))
    return d, gap / norm if norm > 0 else np.array([0.0, 1.0])


def simulate(scenario: Scenario, controller: str, seed: int,
             settings: ClosedLoopSettings | None = None) -> ClosedLoopLog:
    """Run one closed loop of ``controller`` on ``scenario`` with the disturbances of ``seed``.

    Each step ``k``: plan from the estimate ``S_k``, apply ``u_k``, step the plant
    ``x_{k+1} = a(x_k, u_k, w_k, d_k)``, predict the estimator, and on every
    ``measurement_period``-th step update it with ``z = h(x_{k+1}) + v_k``.

    Returns
    -------
    ClosedLoopLog
    """
    cfg = ClosedLoopSettings() if settings is None else settings
    dist = Disturbances.draw(scenario, cfg, seed)
    ctrl = _Controller(controller, scenario, cfg)
    log = ClosedLoopLog(controller, seed, scenario.safety_distance)
    x = dist.initial_state.copy()
    _log_state(log, scenario, ctrl, x)
    with warnings.catch_warnings():
        # the log records the event (log.estimate_lost); campaigns count it
        warnings.simplefilter("ignore", EstimateLostWarning)
        _run(log, scenario, ctrl, cfg, dist, x)
    return log


def _run(log: ClosedLoopLog, scenario: Scenario, ctrl: _Controller, cfg: ClosedLoopSettings,
         dist: Disturbances, x: np.ndarray) -> None:
    model = scenario.model
    for k in range(cfg.steps):
        t0 = time.perf_counter()
        plan = ctrl.plan(k)
        log.plan_seconds.append(time.perf_counter() - t0)
        log.plan_stats.append(plan.stats)
        log.planned_sets.append(plan.predicted)
        u = float(np.atleast_1d(plan.inputs)[0])
        x = model.step(x, [u], dist.process_noise[k], [dist.bias[k]])
        ctrl.filter.predict([u])
        if (k + 1) % scenario.measurement_period == 0:
            log.measured_steps.append(k + 1)
            log.predicted_before_update.append(ctrl.estimate())
            z = model.measure(x, "ranges") + dist.measurement_noise[k]
            ctrl.filter.update(z, "ranges")
        if isinstance(ctrl.filter, SetOfDensitiesFilter) and log.estimate_lost is None:
            log.estimate_lost = ctrl.filter.lost
        log.inputs.append(u)
        log.true_bias.append(float(dist.bias[k]))
        _log_state(log, scenario, ctrl, x)
        if log.true_distances[-1] <= 0.0:
            log.crashed = True
            if cfg.stop_on_crash:
                break
        if log.estimate_lost is not None and cfg.stop_on_estimate_lost:
            break


def _log_state(log: ClosedLoopLog, scenario: Scenario, ctrl: _Controller,
               x: np.ndarray) -> None:
    est = ctrl.estimate()
    pos = x[:2]
    d, normal = _true_distance(scenario, pos)
    cov_pos = est.cov[:2, :2]
    log.true_states.append(x.copy())
    log.centers.append(est.center.copy())
    log.shapes.append(np.array(est.mean_set.shape))
    log.covs.append(np.array(est.cov))
    log.true_distances.append(d)
    log.normal_sigmas.append(float(np.sqrt(normal @ cov_pos @ normal)))
    log.contained.append(bool(est.confidence_set(3.0).project([0, 1]).contains(pos, tol=1e-9)))
    log.bias_estimates.append(ctrl.bias_estimate())
