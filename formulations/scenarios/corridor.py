"""A unicycle driving along a corridor past a polygon obstacle, with a turn-rate bias.

State ``(x, y, θ)``, inputs ``u = (v, ω)`` (distance per step, turn per step), a
systematic turn-rate error ``d`` and Gaussian noise on all three states:

    θ⁺ = θ + ω + d + w_θ,   x⁺ = x + v cos θ⁺ + w_x,   y⁺ = y + v sin θ⁺ + w_y.

The corridor is the strip ``0 < y < width`` (two half-plane walls) with a convex
trapezoid standing on its lower wall; ranges and bearings to beacons on the upper
wall are measured every ``measurement_period``-th step. The reward is the wall-following
reward (keep the safety distance to the nearest wall or obstacle, heading along
the corridor) plus ``β v``, so the planner has a reason to drive on. The inputs
are a grid of 2 speeds × 5 turn rates.

The parameters put the obstacle where it matters: driving along the lower wall,
the robot has to climb over the trapezoid, and a controller that measures the
centre's distance instead of the mean set's lets the true position below the
safety distance there (``docs/results/campaign-corridor*``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product
from typing import ClassVar

import casadi as ca
import numpy as np

from setnmpc import Ellipsoid, GaussianSet, Model
from setnmpc.errors import InvalidInputError, InvalidTypeError
from setnmpc.validation import as_float_array, as_points, as_positive, as_real, check_finite

from ..geometry import HalfPlane, Polygon, Walls
from ..planning import PlanningProblem
from ..rewards import DistanceFunction, SetReward, WallFollowingReward
from .figure import FigureStyle
from .plant import RangeSensingExperiment, planar_pose_set
from .preset import ScenarioPreset, check_options, integer_fields, parameters_from

_DEG = np.pi / 180.0


@dataclass(frozen=True)
class CorridorParameters:
    """Parameters of the corridor scenario (metres, radians, steps).

    Raises
    ------
    ValueError
        If a width, σ or the safety distance is not a finite number ``> 0``,
        ``horizon`` or ``measurement_period`` is not an integer ``>= 1``, ``start``
        is not a pose ``(x, y, θ)`` or the speeds or turn rates are empty.
    """

    angle_fields: ClassVar[tuple[str, ...]] = ("bias_bound", "sigma_heading",
                                               "initial_sigma_heading", "bearing_sigma")
    """Fields in radians; scenario files may give them in degrees as ``<name>_deg``."""

    width: float = 1.0
    """Corridor width: walls at ``y = 0`` and ``y = width``."""
    obstacle: tuple[tuple[float, float], ...] = ((1.2, 0.0), (2.8, 0.0), (2.3, 0.3),
                                                 (1.7, 0.3))
    """Vertices of the convex obstacle (counter-clockwise), standing on the lower wall."""
    beacons: tuple[tuple[float, float], ...] = ((0.0, 1.0), (2.0, 1.0), (4.0, 1.0))
    """Beacon positions for the range and bearing measurements."""
    range_sigma: float = 0.02
    """σ of the ranges."""
    bearing_sigma: float = 1.0 * _DEG
    """σ of the bearings."""
    measurement_period: int = 5
    """Ranges every this many steps."""
    speeds: tuple[float, ...] = (0.02, 0.04)
    """The discrete speeds (metres per step)."""
    turn_rates_deg: tuple[float, ...] = (-8.0, -4.0, 0.0, 4.0, 8.0)
    """The discrete turn rates (degrees per step)."""
    bias_bound: float = 1.0 * _DEG
    """``d_max`` of the turn-rate bias (radians per step)."""
    sigma_position: float = 0.001
    """σ of the per-step position noise."""
    sigma_heading: float = 0.2 * _DEG
    """σ of the per-step heading noise."""
    initial_sigma_position: float = 0.01
    """Initial standard deviation of x and y."""
    initial_sigma_heading: float = 0.01
    """Initial standard deviation of θ."""
    initial_bound_position: float = 0.02
    """Half-width of the initial set of means in x and y."""
    start: tuple[float, float, float] = (0.0, 0.15, 0.0)
    """The start state ``(x, y, θ)``."""
    safety_distance: float = 0.1
    """``s``: the distance to keep from walls and obstacle."""
    horizon: int = 3
    """``N`` of the planner."""
    alpha: float = 0.01
    """Heading weight of the wall-following reward."""
    progress_weight: float = 0.5
    """``β`` of the progress reward ``β v``."""
    heading_cap_deg: float = 45.0
    """Predicted headings beyond ±this many degrees score like a violation."""
    ekf_bias_walk_factor: float = 0.1
    """σ_b of the EKF baseline's bias random walk as a fraction of ``bias_bound``."""

    def __post_init__(self) -> None:
        for name in ("width", "range_sigma", "bearing_sigma", "sigma_position", "sigma_heading",
                     "initial_sigma_position", "initial_sigma_heading", "safety_distance"):
            as_positive(getattr(self, name), name)
        integer_fields(self, {"horizon": 1, "measurement_period": 1})
        for name in ("bias_bound", "initial_bound_position", "alpha", "progress_weight",
                     "heading_cap_deg", "ekf_bias_walk_factor"):
            as_real(getattr(self, name), name, minimum=0.0)
        if isinstance(self.start, str) or as_float_array(self.start, "start").shape != (3,):
            raise InvalidInputError(f"start must be (x, y, θ), got {self.start!r}",
                                    argument='start')
        check_finite(np.asarray(self.start, dtype=float), "start")
        for name in ("speeds", "turn_rates_deg"):
            values = as_float_array(getattr(self, name), name)
            if values.ndim != 1 or values.size == 0:
                raise InvalidInputError(f"{name} must be a non-empty sequence of numbers, "
                                        f"got {getattr(self, name)!r}", argument=name)
            check_finite(values, name)
        for name in ("obstacle", "beacons"):
            points = as_float_array(getattr(self, name), name)
            if points.ndim != 2 or points.shape[1:] != (2,) or len(points) == 0:
                raise InvalidInputError(f"{name} must be a non-empty sequence of (x, y) points, "
                                        f"got {getattr(self, name)!r}", argument=name)
            check_finite(points, name)


def unicycle_model(beacons: object) -> Model:
    """The unicycle's :class:`setnmpc.Model` with measurement ``"beacons"``.

    ``"beacons"`` stacks the ranges ``‖p − b_i‖`` and the bearings
    ``atan2(b_y − y, b_x − x) − θ`` to every beacon (beacons above the robot, so
    the bearings stay away from the ±π cut).

    Parameters
    ----------
    beacons : array_like, shape (L, 2)
        Beacon positions ``b_i``.

    Returns
    -------
    Model
        SX model with states ``(x, y, θ)``, inputs ``(v, ω)``, three noise
        components, a scalar turn-rate error and the ``2L`` values of ``"beacons"``
        (the ``L`` ranges, then the ``L`` bearings).
    """
    marks = as_points(beacons, "beacons", 2)
    x, u, w, d = ca.SX.sym("x", 3), ca.SX.sym("u", 2), ca.SX.sym("w", 3), ca.SX.sym("d")
    heading = x[2] + u[1] + d
    dynamics = ca.vertcat(x[0] + u[0] * ca.cos(heading) + w[0],
                          x[1] + u[0] * ca.sin(heading) + w[1], heading + w[2])
    ranges = [ca.sqrt((x[0] - bx) ** 2 + (x[1] - by) ** 2) for bx, by in marks]
    bearings = [ca.atan2(by - x[1], bx - x[0]) - x[2] for bx, by in marks]
    return Model(x, u, w, d, dynamics, {"beacons": ca.vertcat(*ranges, *bearings)},
                 name="unicycle")


@dataclass(frozen=True)
class ProgressReward(SetReward):
    """A state reward plus ``β`` times the speed ``u[0]``: keep safe and drive on.

    Parameters
    ----------
    state_reward : SetReward
        The state part ``r(S)`` (here the wall-following reward).
    weight : float
        ``β``.
    max_speed : float
        The largest speed (the bound of the input part for pruning).

    Raises
    ------
    InvalidTypeError
        If ``state_reward`` is not a :class:`~formulations.SetReward`, or ``weight``
        or ``max_speed`` is not a real number.
    InvalidInputError
        If ``weight`` or ``max_speed`` is negative or not finite.
    """

    state_reward: SetReward
    weight: float
    max_speed: float

    def __post_init__(self) -> None:
        if not isinstance(self.state_reward, SetReward):
            raise InvalidTypeError("state_reward must be a SetReward, got "
                                   f"{type(self.state_reward).__name__}", argument="state_reward")
        as_real(self.weight, "weight", minimum=0.0)
        as_real(self.max_speed, "max_speed", minimum=0.0)

    @property
    def state_sup(self) -> float:  # type: ignore[override]
        """The state part's ``state_sup``."""
        return self.state_reward.state_sup

    @property
    def input_sup(self) -> float:  # type: ignore[override]
        """``β · max_speed``: the input part's bound."""
        return self.weight * self.max_speed

    def required_dim(self) -> int:
        """Smallest state dimension that has every coordinate the state part reads.

        Returns
        -------
        int
            The state part's ``required_dim()``.
        """
        return self.state_reward.required_dim()  # type: ignore[attr-defined]

    def state_values(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     distance: DistanceFunction) -> np.ndarray:
        """``r(S)`` of the state part.

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres of the mean sets.
        shapes : numpy.ndarray, shape (B, n, n)
            Shapes of the mean sets.
        covs : numpy.ndarray, shape (B, n, n)
            Covariances.
        distance : DistanceFunction
            The distance function handed to the state part.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The state part's :meth:`~formulations.SetReward.state_values`.
        """
        return self.state_reward.state_values(centers, shapes, covs, distance)

    def state_bounds(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     lower: DistanceFunction, upper: DistanceFunction
                     ) -> tuple[np.ndarray, np.ndarray] | None:
        """The state part's bounds of ``r``.

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres of the mean sets.
        shapes : numpy.ndarray, shape (B, n, n)
            Shapes of the mean sets.
        covs : numpy.ndarray, shape (B, n, n)
            Covariances.
        lower, upper : DistanceFunction
            Distance functions that bound the exact distance from below and above.

        Returns
        -------
        tuple of numpy.ndarray, shape (B,), or None
            The state part's :meth:`~formulations.SetReward.state_bounds`.
        """
        return self.state_reward.state_bounds(centers, shapes, covs, lower, upper)

    def input_values(self, inputs: np.ndarray) -> np.ndarray:
        """``q(u) = β v``, the weighted speed.

        Parameters
        ----------
        inputs : array_like, shape (B, nu)
            The inputs, the speed ``v`` in column 0.

        Returns
        -------
        numpy.ndarray, shape (B,)
            ``weight · inputs[:, 0]``.
        """
        return self.weight * np.asarray(inputs)[:, 0]


@dataclass(frozen=True)
class CorridorScenario(RangeSensingExperiment):
    """The corridor experiment built from :class:`CorridorParameters`.

    The experiment pieces (``sensors``, ``plant``, ``set_filter``, ``bias_ekf``)
    come from :class:`~formulations.scenarios.plant.RangeSensingExperiment`.
    """

    parameters: CorridorParameters
    """The parameters everything below was built from."""
    model: Model = field(repr=False)
    """The unicycle's dynamics and the measurement ``"beacons"``."""
    noise_cov: np.ndarray = field(repr=False)
    """``C_w = diag(σ_p², σ_p², σ_θ²)``."""
    bias_set: Ellipsoid = field(repr=False)
    """``E(0, d_max²)``, the turn-rate-bias bound."""
    initial_set: GaussianSet = field(repr=False)
    """``(E(start, diag(b², b², 0)), diag(σ_p0², σ_p0², σ_θ0²))``."""
    inputs: np.ndarray = field(repr=False)
    """The input grid, rows ``(v, ω)``, shape ``(len(speeds)·len(turn_rates), 2)``."""
    measurement_noise_cov: np.ndarray = field(repr=False)
    """``R = diag(σ_r², …, σ_b², …)`` of the stacked ranges and bearings."""
    wall: Walls = field(repr=False)
    """Lower wall, upper wall and the obstacle."""
    name: str = "corridor"
    """What figures and logs call the scenario."""
    sensor_name: str = "beacons"
    """The model's measurement function the sensor reads."""
    position_indices: tuple[int, int] = (0, 1)
    """State coordinates of the position ``(x, y)``."""
    heading_index: int = 2
    """State coordinate of the heading ``θ``."""
    controllers: tuple[str, ...] = ("sets-of-densities", "ekf", "ekf-margin")
    """The registered controllers a run or campaign compares by default."""
    figure: FigureStyle = field(default_factory=lambda: FigureStyle(
        bias_scale=180.0 / np.pi, bias_label="turn-rate bias [°/step]",
        view=((-0.1, 4.8), (-0.08, 1.08))), repr=False)
    """Degrees per step in the bias panel, a fixed view of the whole corridor."""

    @property
    def safety_distance(self) -> float:
        """``s``."""
        return self.parameters.safety_distance

    @property
    def measurement_period(self) -> int:
        """Beacons measured every this many steps."""
        return self.parameters.measurement_period

    @property
    def ekf_bias_sigma(self) -> float:
        """σ_b of the EKF baseline's bias random walk per step."""
        return self.parameters.ekf_bias_walk_factor * self.parameters.bias_bound

    def problem(self, horizon: int | None = None, use: str = "set", kappa: float = 0.0,
                **options: object) -> PlanningProblem:
        """Keep the safety distance, head along the corridor, drive on.

        Parameters
        ----------
        horizon : int, optional
            ``N`` (default: the parameters' ``horizon``).
        use : {"set", "mean"}, optional
            Which ellipsoid the wall-following reward measures (see
            :class:`~formulations.rewards.WallFollowingReward`).
        kappa : float, optional
            Its κ-σ stochastic margin, ``>= 0``.
        **options
            Further :class:`~formulations.planning.PlanningProblem` fields
            (``measurements``, ``inflate``, ...).

        Returns
        -------
        PlanningProblem
            Stage reward :class:`ProgressReward` of the wall-following reward
            (with the parameters' heading cap) and ``β v``; terminal reward the
            wall-following one; the input grid, and its bounding box for
            continuous planners.
        """
        check_options(options, PlanningProblem, "PlanningProblem",
                      taken=("model", "noise_cov", "bias_set", "horizon", "stage_reward",
                             "terminal_reward", "inputs", "input_bounds"))
        par = self.parameters
        wall_reward = WallFollowingReward(
            wall=self.wall, safety_distance=par.safety_distance, alpha=par.alpha,
            heading_cap=par.heading_cap_deg * _DEG, use=use, kappa=kappa)  # type: ignore[arg-type]
        reward = ProgressReward(wall_reward, par.progress_weight, float(max(par.speeds)))
        return PlanningProblem(model=self.model, noise_cov=self.noise_cov,
                               bias_set=self.bias_set,
                               horizon=par.horizon if horizon is None else horizon,
                               stage_reward=reward, terminal_reward=wall_reward,
                               inputs=self.inputs,
                               input_bounds=(self.inputs.min(axis=0), self.inputs.max(axis=0)),
                               **options)  # type: ignore[arg-type]


def corridor_scenario(**overrides: object) -> CorridorScenario:
    """The corridor scenario with any :class:`CorridorParameters` overridden.

    Parameters
    ----------
    **overrides
        Fields of :class:`CorridorParameters` (radians for angles).

    Returns
    -------
    CorridorScenario
        The walls (the half-planes ``y ≤ 0`` and ``y ≥ width``) and the obstacle,
        the unicycle model to the beacons, and the noise, bias bound, initial set
        and input grid of the parameters.

    Raises
    ------
    TypeError
        For a keyword that is not a parameter name.
    ValueError
        For a parameter value :class:`CorridorParameters` rejects.
    """
    par = parameters_from(CorridorParameters, overrides, "corridor")
    marks = np.asarray(par.beacons, dtype=float)
    grid = np.array(list(product(par.speeds, np.asarray(par.turn_rates_deg) * _DEG)))
    walls = Walls([HalfPlane([0.0, 1.0], 0.0), HalfPlane([0.0, -1.0], -par.width),
                   Polygon(par.obstacle)])
    return CorridorScenario(
        parameters=par, model=unicycle_model(marks),
        noise_cov=np.diag([par.sigma_position**2] * 2 + [par.sigma_heading**2]),
        bias_set=Ellipsoid([0.0], [[par.bias_bound**2]]),
        initial_set=planar_pose_set(par.start, par.initial_bound_position,
                                    par.initial_sigma_position, par.initial_sigma_heading),
        inputs=grid, wall=walls,
        measurement_noise_cov=np.diag([par.range_sigma**2] * len(marks)
                                      + [par.bearing_sigma**2] * len(marks)))


corridor_scenario.parameter_type = CorridorParameters  # type: ignore[attr-defined]

#: The corridor's preset: the defaults of :class:`CorridorParameters`, 120 steps.
PRESETS = {"corridor": ScenarioPreset(corridor_scenario, {}, {"steps": 120})}
