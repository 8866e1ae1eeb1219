"""A unicycle crossing a room to a goal among convex obstacles, one of them moving.

State ``(x, y, θ)``, inputs ``u = (v, ω)`` (distance and turn per step), a constant
unknown turn-rate bias ``d`` (a miscalibrated steering: :class:`setnmpc.Constant`)
and Gaussian noise on all three states:

    θ⁺ = θ + ω + d + w_θ,   x⁺ = x + v cos θ⁺ + w_x,   y⁺ = y + v sin θ⁺ + w_y.

The room is the rectangle ``[0, width] × [0, depth]`` (four half-plane walls) with
a square, a triangle and a box that moves by ``obstacle_velocity`` per step across
the robot's way (:class:`formulations.MovingWall`). Ranges to beacons on the walls
are measured every ``measurement_period``-th step; each beacon stands up to
``beacon_offset_bound`` from where the map puts it, a constant survey error the
set filter carries as constant measurement parameters (the plant measures to the
true beacons: ``formulations.scenarios.survey_error.SurveyErrorPlant``).

The reward is the navigation reward a user writes for it: the goal reward of the
member farthest from the goal plus the clearance reward (zero while the worst
member keeps ``s`` from every wall and obstacle, the graded penalty otherwise),
the moving box measured at the plant's time of every predicted set.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product
from typing import Any, ClassVar, Literal, cast

import casadi as ca
import numpy as np

from setnmpc import (
    BiasAugmentedEKF,
    Box,
    Constant,
    Ellipsoid,
    GaussianSet,
    Model,
    StructuredSetFilter,
)
from setnmpc.errors import InvalidInputError
from setnmpc.validation import as_int, as_real

from ..geometry import HalfPlane, Polygon, Walls
from ..moving import MovingWall
from ..navigation_rewards import ClearanceReward, GoalReward
from ..planning import PlanningProblem
from .figure import FigureStyle
from .plant import RangeSensingExperiment, SimulatedPlant, planar_pose_set
from .preset import ScenarioPreset, parameters_from
from .survey_error import SurveyErrorPlant

_DEG = np.pi / 180.0
#: Steps between two jumps of the plant's turn-rate bias: longer than any run, so the
#: bias drawn at the start is constant for the whole run.
_NEVER = 10**9


@dataclass(frozen=True)
class RoomParameters:
    """Parameters of the room scenario (metres, radians, steps).

    Raises
    ------
    ValueError
        If a size, σ, bound or distance is not a finite number of its sign, an
        integer field is not an integer ``>= 1``, a point has the wrong length,
        the goal or start lies outside the room, or the speeds or turn rates are
        empty.
    """

    angle_fields: ClassVar[tuple[str, ...]] = ("bias_bound", "sigma_heading")
    """Fields in radians; scenario files may give them in degrees as ``<name>_deg``."""

    width: float = 4.0
    """Room extent along x: walls at ``x = 0`` and ``x = width``."""
    depth: float = 3.0
    """Room extent along y: walls at ``y = 0`` and ``y = depth``."""
    obstacles: tuple[tuple[tuple[float, float], ...], ...] = (
        ((1.2, 0.9), (1.8, 0.9), (1.8, 1.5), (1.2, 1.5)),
        ((2.3, 1.9), (3.1, 1.7), (2.8, 2.4)))
    """Fixed convex obstacles (vertices counter-clockwise): a square and a triangle."""
    moving_obstacle: tuple[tuple[float, float], ...] = ((2.5, 0.0), (2.9, 0.0), (2.9, 0.4),
                                                        (2.5, 0.4))
    """The box that moves, at time 0."""
    obstacle_velocity: tuple[float, float] = (0.0, 0.006)
    """Its translation per step."""
    beacons: tuple[tuple[float, float], ...] = ((0.0, 3.0), (4.0, 3.0), (2.0, 0.0))
    """Surveyed beacon positions (ranges are measured to them)."""
    beacon_offset_bound: float = 0.05
    """``b``: each true beacon lies within ``b`` of its surveyed position."""
    learn_constants: bool = True
    """Whether the set filter learns the constants (:class:`setnmpc.Constant`'s ``learn``)."""
    range_sigma: float = 0.02
    """σ of the ranges."""
    measurement_period: int = 2
    """Ranges every this many steps."""
    speeds: tuple[float, ...] = (0.02, 0.04)
    """The discrete speeds (metres per step)."""
    turn_rates_deg: tuple[float, ...] = (-10.0, -5.0, 0.0, 5.0, 10.0)
    """The discrete turn rates (degrees per step)."""
    bias_bound: float = 0.5 * _DEG
    """``d_max`` of the constant turn-rate bias (radians per step)."""
    sigma_position: float = 0.002
    """σ of the per-step position noise."""
    sigma_heading: float = 0.2 * _DEG
    """σ of the per-step heading noise."""
    initial_sigma_position: float = 0.01
    """Initial standard deviation of x and y."""
    initial_sigma_heading: float = 0.01
    """Initial standard deviation of θ."""
    initial_bound_position: float = 0.02
    """Half-width of the initial set of means in x and y."""
    start: tuple[float, float, float] = (0.4, 0.4, 0.0)
    """The start state ``(x, y, θ)``."""
    goal: tuple[float, float] = (3.5, 2.6)
    """The goal position."""
    goal_radius: float = 0.15
    """The goal counts as reached once the true position is this close."""
    goal_weight: float = 0.1
    """``w`` of the goal reward ``−w · max_m ‖Pos m − goal‖²``."""
    safety_distance: float = 0.15
    """``s``: the clearance to keep from walls and obstacles."""
    horizon: int = 2
    """``N`` of the planner (2: 110 nodes a plan; the goal is reached as with 3, at a
    fifth of the time per plan)."""
    ekf_bias_walk_factor: float = 0.01
    """σ_b of the EKF baselines' bias random walk as a fraction of ``bias_bound`` (the
    near-constant walk an EKF user picks for a constant bias)."""

    def __post_init__(self) -> None:
        for name in ("width", "depth", "range_sigma", "sigma_position", "sigma_heading",
                     "initial_sigma_position", "initial_sigma_heading", "safety_distance",
                     "goal_radius", "goal_weight", "bias_bound"):
            as_real(getattr(self, name), name, minimum=0.0, strict=True)
        for name in ("beacon_offset_bound", "initial_bound_position"):
            as_real(getattr(self, name), name, minimum=0.0)
        for name in ("horizon", "measurement_period"):
            as_int(getattr(self, name), name, minimum=1)
        for name, size in (("start", 3), ("goal", 2), ("obstacle_velocity", 2)):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (size,) or not np.all(np.isfinite(value)):
                raise InvalidInputError(f"{name} must be {size} finite numbers, got "
                                        f"{getattr(self, name)!r}", argument=name)
        for name in ("start", "goal"):
            x, y = np.asarray(getattr(self, name), dtype=float)[:2]
            if not (0.0 < x < self.width and 0.0 < y < self.depth):
                raise InvalidInputError(f"{name} {getattr(self, name)!r} lies outside the "
                                        f"room [0, {self.width}] x [0, {self.depth}]",
                                        argument=name)
        if not self.speeds or not self.turn_rates_deg:
            raise InvalidInputError("speeds and turn_rates_deg must be non-empty",
                                    argument="speeds")


def room_model(beacons: object, beacon_parameters: bool = False) -> Model:
    """The unicycle's :class:`setnmpc.Model` with the measurement ``"ranges"``.

    ``"ranges"`` stacks ``‖p − b_i − δ_i‖`` to every beacon; with
    ``beacon_parameters`` the offsets ``δ_i`` are the model's measurement
    parameters ``p = (δ_1, …, δ_L)`` (``2L`` of them), otherwise ``δ = 0``.

    Parameters
    ----------
    beacons : array_like, shape (L, 2)
        Surveyed beacon positions ``b_i``.
    beacon_parameters : bool
        Whether the beacon offsets are parameters ``p``.

    Returns
    -------
    Model
        SX model with states ``(x, y, θ)``, inputs ``(v, ω)``, three noise
        components and a scalar turn-rate error.
    """
    x, u, w, d = ca.SX.sym("x", 3), ca.SX.sym("u", 2), ca.SX.sym("w", 3), ca.SX.sym("d")
    heading = x[2] + u[1] + d
    dynamics = ca.vertcat(x[0] + u[0] * ca.cos(heading) + w[0],
                          x[1] + u[0] * ca.sin(heading) + w[1], heading + w[2])
    marks = np.asarray(beacons, dtype=float)
    if not beacon_parameters:
        ranges = [ca.sqrt((x[0] - bx) ** 2 + (x[1] - by) ** 2) for bx, by in marks]
        return Model(x, u, w, d, dynamics, {"ranges": ca.vertcat(*ranges)}, name="room unicycle")
    p = ca.SX.sym("p", 2 * len(marks))
    ranges = [ca.sqrt((x[0] - bx - p[2 * i]) ** 2 + (x[1] - by - p[2 * i + 1]) ** 2)
              for i, (bx, by) in enumerate(marks)]
    return Model(x, u, w, d, dynamics, {"ranges": ca.vertcat(*ranges)}, name="room unicycle",
                 p=p)


@dataclass(frozen=True)
class RoomScenario(RangeSensingExperiment):
    """The room experiment built from :class:`RoomParameters`.

    The experiment pieces (``sensors``, ``plant``, ``set_filter``, ``bias_ekf``)
    come from :class:`~formulations.scenarios.plant.RangeSensingExperiment`; the set
    filter is a :class:`setnmpc.StructuredSetFilter` with the turn-rate bias and the
    beacon offsets as :class:`setnmpc.Constant` errors.
    """

    parameters: RoomParameters
    """The parameters everything below was built from."""
    model: Model = field(repr=False)
    """The unicycle's dynamics and the measurement ``"ranges"`` (to the surveyed beacons)."""
    noise_cov: np.ndarray = field(repr=False)
    """``C_w = diag(σ_p², σ_p², σ_θ²)``."""
    bias_set: Ellipsoid = field(repr=False)
    """``E(0, d_max²)``, the turn-rate-bias bound."""
    initial_set: GaussianSet = field(repr=False)
    """``(E(start, diag(b², b², 0)), diag(σ_p0², σ_p0², σ_θ0²))``."""
    inputs: np.ndarray = field(repr=False)
    """The input grid, rows ``(v, ω)``."""
    measurement_noise_cov: np.ndarray = field(repr=False)
    """``R = σ_r² I`` of the stacked ranges."""
    wall: Walls = field(repr=False)
    """The four room walls, the fixed obstacles and the moving box."""
    name: str = "room"
    """What figures and logs call the scenario."""
    sensor_name: str = "ranges"
    """The model's measurement function the sensor reads."""
    position_indices: tuple[int, int] = (0, 1)
    """State coordinates of the position ``(x, y)``."""
    heading_index: int = 2
    """State coordinate of the heading ``θ``."""
    controllers: tuple[str, ...] = ("sets-of-densities", "ekf", "ekf-margin", "ekf-offsets")
    """The registered controllers a run or campaign compares by default."""
    planner_options: dict[str, object] = field(
        default_factory=lambda: {"kernel": "batched"}, repr=False)
    """Options of the built-in controllers' tree planner: the batched numpy path, whose
    vectorized polygon distances plan this room in 0.12–0.16 s (N = 3, 1,110 nodes)
    against 0.37–0.47 s for the compiled kernel of the polygons' symbolic distances,
    which also takes minutes to compile (median plans of 60-step closed loops,
    ``docs/room.md``)."""
    figure: FigureStyle = field(default_factory=lambda: FigureStyle(
        bias_scale=180.0 / np.pi, bias_label="turn-rate bias [°/step]",
        view=((-0.15, 4.15), (-0.15, 3.15)), equal_aspect=True), repr=False)
    """Degrees per step in the bias panel; the whole room, equal aspect."""

    @property
    def goal(self) -> np.ndarray:
        """The goal position (the ``goal_step`` metric's target)."""
        return np.asarray(self.parameters.goal, dtype=float)

    @property
    def goal_radius(self) -> float:
        """How close the true position must come for the goal to count as reached."""
        return self.parameters.goal_radius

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
        """σ_b of the EKF baselines' bias random walk per step."""
        return self.parameters.ekf_bias_walk_factor * self.parameters.bias_bound

    @property
    def ekf_measurement_noise_cov(self) -> np.ndarray:
        """``R`` of the EKF baselines: the range noise plus the survey error's variance.

        An EKF user facing beacons known to ``±b`` inflates ``R`` by the variance of
        a uniform offset in the disc of radius ``b`` along the line of sight, ``b²/4``.
        """
        b = self.parameters.beacon_offset_bound
        return self.measurement_noise_cov + 0.25 * b * b * np.eye(len(self.measurement_noise_cov))

    def bias_jump(self, settings: object = None) -> tuple[int, int]:
        """The turn-rate bias never jumps: one value, drawn in its bound, for the whole run.

        Parameters
        ----------
        settings : object, optional
            Unused (a jumping bias is not this scenario's error).

        Returns
        -------
        tuple of int
            A piece longer than any run.
        """
        return (_NEVER, _NEVER)

    def plant(self, settings: object = None) -> SimulatedPlant:
        """The true system: ranges to the true (offset) beacons, a constant turn-rate bias.

        Parameters
        ----------
        settings : object, optional
            Unused (see :meth:`bias_jump`).

        Returns
        -------
        SimulatedPlant
            A ``formulations.scenarios.survey_error.SurveyErrorPlant``.
        """
        beacons = np.asarray(self.parameters.beacons, dtype=float)
        return SurveyErrorPlant(self.model, self.initial_set, self.noise_cov, self.bias_set,
                                self.sensors, self.bias_jump(settings), beacons,
                                self.parameters.beacon_offset_bound, self.sensor_name,
                                self.position_indices)

    def set_filter(self, **options: Any) -> StructuredSetFilter:
        """The structured set filter: the turn-rate bias and the beacon offsets as constants.

        Parameters
        ----------
        **options
            Keyword arguments of :class:`setnmpc.StructuredSetFilter` (``gain``,
            ``lam``, ...).

        Returns
        -------
        StructuredSetFilter
            On :func:`room_model` with beacon parameters; the bias a
            ``Constant(Box(0, d_max))``, each offset a ``Constant`` disc of radius
            ``b`` (learned when ``learn_constants``).
        """
        par = self.parameters
        learn = bool(par.learn_constants)
        beacons = np.asarray(par.beacons, dtype=float)
        b = par.beacon_offset_bound
        errors = Constant(Box([0.0], [par.bias_bound]), learn=learn)
        parameters = None
        model = self.model
        if b > 0:
            model = room_model(beacons, beacon_parameters=True)
            disc = Ellipsoid(np.zeros(2), b * b * np.eye(2))
            parameters = [Constant(disc, learn=learn) for _ in range(len(beacons))]
        return StructuredSetFilter(model, self.initial_set, self.noise_cov, errors,
                                   {self.sensor_name: self.measurement_noise_cov},
                                   parameters=parameters, **options)

    def bias_ekf(self) -> BiasAugmentedEKF:
        """The EKF on ``(x, d)`` with a near-constant bias walk and ``R`` inflated for the survey.

        Returns
        -------
        BiasAugmentedEKF
            See :meth:`RangeSensingExperiment.bias_ekf`, with
            :attr:`ekf_measurement_noise_cov`.
        """
        return super().bias_ekf()

    def offset_ekf(self) -> BiasAugmentedEKF:
        """The EKF with each beacon's survey offset as two constant states.

        What a navigation engineer builds when told the survey error is constant: the
        EKF of :meth:`bias_ekf` on ``(x, d, δ_1, …, δ_L)``, the offsets with zero
        process noise and prior ``N(0, b²/4 I)`` (the variance per coordinate of a
        uniform offset in the disc of radius ``b``), ranges
        ``‖(x, y) − b_i − δ_i‖`` with ``R = σ_r² I``.

        Returns
        -------
        BiasAugmentedEKF
            A new filter at that prior.

        Raises
        ------
        InvalidInputError
            When the room has no survey error (``beacon_offset_bound = 0``).
        """
        par = self.parameters
        b = par.beacon_offset_bound
        if b == 0:
            raise InvalidInputError("the offset-state EKF needs a survey error: "
                                    "beacon_offset_bound is 0 in this room",
                                    argument="beacon_offset_bound")
        model = room_model(np.asarray(par.beacons, dtype=float), beacon_parameters=True)
        return self.parameter_ekf(model, b**2 / 4.0)

    def problem(self, horizon: int | None = None, use: str = "set", kappa: float = 0.0,
                **options: object) -> PlanningProblem:
        """Reach the goal, keep ``s`` from every wall and obstacle.

        Parameters
        ----------
        horizon : int, optional
            ``N`` (default: the parameters' ``horizon``).
        use : {"set", "mean"}, optional
            What the clearance reward measures: the mean set, or its centre only.
        kappa : float, optional
            Its κ-σ stochastic margin, ``>= 0``.
        **options
            Further :class:`~formulations.planning.PlanningProblem` fields.

        Returns
        -------
        PlanningProblem
            Stage and terminal reward ``GoalReward + ClearanceReward``; the input
            grid, and its bounding box for continuous planners.
        """
        par = self.parameters
        reward = (GoalReward(par.goal, weight=par.goal_weight)
                  + ClearanceReward(self.wall, par.safety_distance, kappa=kappa,
                                    use=cast(Literal["set", "mean"], use)))
        return PlanningProblem(model=self.model, noise_cov=self.noise_cov,
                               bias_set=self.bias_set,
                               horizon=par.horizon if horizon is None else horizon,
                               stage_reward=reward, inputs=self.inputs,
                               input_bounds=(self.inputs.min(axis=0), self.inputs.max(axis=0)),
                               **options)  # type: ignore[arg-type]


def room_walls(par: RoomParameters) -> Walls:
    """The four room walls (half-planes outside the room), the obstacles and the moving box.

    Parameters
    ----------
    par : RoomParameters
        Sizes and obstacles.

    Returns
    -------
    Walls
        The union, the moving box last.
    """
    sides = [HalfPlane([1.0, 0.0], 0.0), HalfPlane([-1.0, 0.0], -par.width),
             HalfPlane([0.0, 1.0], 0.0), HalfPlane([0.0, -1.0], -par.depth)]
    fixed = [Polygon(vertices) for vertices in par.obstacles]
    moving = MovingWall(Polygon(par.moving_obstacle), par.obstacle_velocity)
    return Walls([*sides, *fixed, moving])


def room_scenario(**overrides: object) -> RoomScenario:
    """The room scenario with any :class:`RoomParameters` overridden.

    Parameters
    ----------
    **overrides
        Fields of :class:`RoomParameters` (radians for angles).

    Returns
    -------
    RoomScenario
        The walls and obstacles, the unicycle model to the surveyed beacons, and
        the noise, bias bound, initial set and input grid of the parameters.

    Raises
    ------
    TypeError
        For a keyword that is not a parameter name.
    ValueError
        For a parameter value :class:`RoomParameters` rejects.
    """
    par = parameters_from(RoomParameters, overrides, "room")
    beacons = np.asarray(par.beacons, dtype=float)
    grid = np.array(list(product(par.speeds, np.asarray(par.turn_rates_deg) * _DEG)))
    return RoomScenario(
        parameters=par, model=room_model(beacons),
        noise_cov=np.diag([par.sigma_position**2] * 2 + [par.sigma_heading**2]),
        bias_set=Ellipsoid([0.0], [[par.bias_bound**2]]),
        initial_set=planar_pose_set(par.start, par.initial_bound_position,
                                    par.initial_sigma_position, par.initial_sigma_heading),
        inputs=grid, wall=room_walls(par),
        measurement_noise_cov=par.range_sigma**2 * np.eye(len(beacons)))


room_scenario.parameter_type = RoomParameters  # type: ignore[attr-defined]

#: The room's preset: the defaults of :class:`RoomParameters`, 150 steps (the goal is
#: reached near step 110–125).
PRESETS = {"room": ScenarioPreset(room_scenario, {}, {"steps": 150})}
