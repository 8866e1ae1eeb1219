"""A car keeping its lane: a kinematic bicycle with a steering offset and a drifting sensor.

State ``(X, Y, ψ)`` (rear-axle position along and across the lane, heading), input
the steering angle ``δ``, constant speed ``v`` and wheelbase ``L``; a systematic
steering offset ``d`` (an unknown, constant misalignment) and Gaussian noise
``w`` held over each sampling interval (continuous time, discretized by
:meth:`setnmpc.Model.from_ode`, RK4):

    Ẋ = v cos ψ + w_X,   Ẏ = v sin ψ + w_Y,   ψ̇ = (v / L) tan(δ + d) + w_ψ.

The lane markings are walls: the rear axle's lateral position must stay inside
``|Y| < half_width`` (the lane's half-width less the car's). The car keeps right
at the safety distance ``s`` from the right marking, as the source paper's robot
follows its wall (the wall-following reward, eq. 18 of Hekler et al.).

The sensor measures ``(Y + e, ψ)`` every step (a lane camera or GNSS for the
lateral position, a heading reference); its lateral value carries a bias ``e``
that drifts slowly within ``|e| ≤ e_max`` (a bounded random walk, clipped). The set
filter carries ``e`` as a bounded measurement bias ``E(0, diag(e_max², 0))``; the
EKF baselines widen ``R`` by ``e_max²/3`` (the variance of a uniform bias). The
steering offset is drawn once per run, uniform in ``±d_max``. With
``steering_model="constant"`` (the preset) the set filter is
:class:`setnmpc.StructuredSetFilter` with the offset a :class:`setnmpc.Constant` in
``[−d_max, d_max]``, learned from the data when ``learn_constants`` (``setnmpc.learning``),
and the planner predicts it as an error state (``plan_error_states``); with
``"per-step"`` (the default, as every folder made before) the filter carries it as the
per-step bounded bias ``d ∈ E(0, d_max²)``, re-inflated at every step. The EKF
baselines carry it as a random walk. The sensor bias stays a bounded measurement bias
new at every update in either model (a drifting measurement bias is not an error
model the structured filter takes: its parameters are constants).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from setnmpc import (
    Box,
    Constant,
    Ellipsoid,
    GaussianSet,
    Model,
    SetOfDensitiesFilter,
    StructuredSetFilter,
)
from setnmpc.errors import InvalidInputError
from setnmpc.validation import (
    as_bool,
    as_choice,
    as_float_array,
    as_positive,
    as_real,
    check_finite,
)

from ..geometry import HalfPlane, Walls
from ..planning import PlanningProblem
from ..rewards import WallFollowingReward
from .drifting_sensor import DriftingSensorPlant
from .figure import FigureStyle
from .plant import RangeSensingExperiment, planar_pose_set
from .preset import ScenarioPreset, check_options, integer_fields, parameters_from

_DEG = np.pi / 180.0


@dataclass(frozen=True)
class LaneParameters:
    """Parameters of the lane-keeping scenario (metres, radians, seconds, steps).

    Raises
    ------
    ValueError
        If a length, speed, time, σ or bound is not a finite number ``> 0``,
        ``horizon`` is not an integer ``>= 1``, ``start`` is not a pose
        ``(X, Y, ψ)`` inside the lane or ``steering_deg`` is empty.
    """

    angle_fields: ClassVar[tuple[str, ...]] = ("offset_bound", "heading_sigma",
                                               "yaw_rate_sigma", "initial_sigma_heading")
    """Fields in radians; scenario files may give them in degrees as ``<name>_deg``."""

    speed: float = 8.0
    """``v``, metres per second."""
    wheelbase: float = 2.7
    """``L``, metres."""
    dt: float = 0.25
    """Sampling time, seconds."""
    substeps: int = 4
    """RK4 steps per sampling interval."""
    half_width: float = 0.85
    """Lateral room of the rear axle on either side of the lane centre."""
    steering_deg: tuple[float, ...] = (-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0)
    """The discrete steering angles (degrees)."""
    offset_bound: float = 0.5 * _DEG
    """``d_max`` of the steering offset (radians)."""
    sensor_bias_bound: float = 0.1
    """``e_max`` of the lateral sensor bias (metres)."""
    sensor_bias_walk: float = 0.01
    """σ of the sensor bias's random walk per step (metres)."""
    lateral_sigma: float = 0.03
    """σ of the lateral measurement noise."""
    heading_sigma: float = 0.5 * _DEG
    """σ of the heading measurement noise."""
    velocity_sigma: float = 0.05
    """σ of the held velocity noises ``w_X``, ``w_Y`` (metres per second)."""
    yaw_rate_sigma: float = 0.2 * _DEG
    """σ of the held yaw-rate noise ``w_ψ`` (radians per second)."""
    initial_sigma_position: float = 0.02
    """Initial standard deviation of ``X`` and ``Y``."""
    initial_sigma_heading: float = 0.2 * _DEG
    """Initial standard deviation of ``ψ``."""
    initial_bound_position: float = 0.05
    """Half-width of the initial set of means in ``X`` and ``Y``."""
    start: tuple[float, float, float] = (0.0, -0.3, 0.0)
    """The start state ``(X, Y, ψ)``."""
    safety_distance: float = 0.25
    """``s``: the distance to keep from the markings."""
    horizon: int = 3
    """``N`` of the planner."""
    alpha: float = 0.05
    """Heading weight of the wall-following reward."""
    heading_cap_deg: float = 6.0
    """Predicted headings beyond ±this many degrees score like a violation."""
    ekf_bias_walk_factor: float = 0.1
    """σ_b of the EKF baselines' offset random walk as a fraction of ``offset_bound``."""
    steering_model: str = "per-step"
    """How the set filter carries the steering offset: ``"per-step"`` (a new bounded
    bias at every step, :class:`setnmpc.SetOfDensitiesFilter`) or ``"constant"``
    (:class:`setnmpc.StructuredSetFilter` with a :class:`setnmpc.Constant`)."""
    learn_constants: bool = False
    """With ``steering_model="constant"``: learn the offset from the data
    (``Constant(..., learn=True)``); ``False`` carries it at its bound."""

    def __post_init__(self) -> None:
        for name in ("speed", "wheelbase", "dt", "half_width", "offset_bound",
                     "sensor_bias_bound", "lateral_sigma", "heading_sigma", "velocity_sigma",
                     "yaw_rate_sigma", "initial_sigma_position", "initial_sigma_heading",
                     "initial_bound_position", "safety_distance"):
            as_positive(getattr(self, name), name)
        as_real(self.sensor_bias_walk, "sensor_bias_walk", minimum=0.0)
        integer_fields(self, {"horizon": 1, "substeps": 1})
        for name in ("alpha", "heading_cap_deg", "ekf_bias_walk_factor"):
            as_real(getattr(self, name), name, minimum=0.0)
        start = (None if isinstance(self.start, str)
                 else check_finite(as_float_array(self.start, "start"), "start"))
        if start is None or start.shape != (3,) or not abs(start[1]) < self.half_width:
            raise InvalidInputError(f"start must be (X, Y, ψ) with |Y| < half_width, got "
                                    f"{self.start!r}", argument="start")
        steering = as_float_array(self.steering_deg, "steering_deg")
        if steering.ndim != 1 or steering.size == 0:
            raise InvalidInputError("steering_deg must be a non-empty sequence of angles, "
                                    f"got {self.steering_deg!r}", argument="steering_deg")
        check_finite(steering, "steering_deg")
        as_choice(self.steering_model, "steering_model", ("per-step", "constant"))
        as_bool(self.learn_constants, "learn_constants")


def bicycle_model(speed: float = 8.0, wheelbase: float = 2.7, dt: float = 0.25,
                  substeps: int = 4) -> Model:
    """The kinematic bicycle of the module docstring, discretized by RK4.

    Parameters
    ----------
    speed : float
        ``v``.
    wheelbase : float
        ``L``.
    dt : float
        Sampling time.
    substeps : int
        RK4 steps per sampling interval.

    Returns
    -------
    Model
        SX :class:`setnmpc.OdeModel`: states ``(X, Y, ψ)``, input ``δ``, three held
        noise components, the steering offset ``d``; measurement ``"lane"`` =
        ``(Y, ψ)`` (the plant adds the sensor bias).

    Raises
    ------
    InvalidInputError
        If ``speed`` or ``wheelbase`` is not a finite number ``> 0`` (an
        :class:`~setnmpc.InvalidTypeError` for a non-number), or as
        :meth:`setnmpc.Model.from_ode` for ``dt`` and ``substeps``.
    """
    speed, wheelbase = as_positive(speed, "speed"), as_positive(wheelbase, "wheelbase")
    x, u, w, d = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("w", 3), ca.SX.sym("d")
    rhs = ca.vertcat(speed * ca.cos(x[2]) + w[0], speed * ca.sin(x[2]) + w[1],
                     speed / wheelbase * ca.tan(u + d) + w[2])
    return Model.from_ode(x, u, w, d, rhs, dt, {"lane": ca.vertcat(x[1], x[2])},
                          substeps=substeps, name="bicycle")


@dataclass(frozen=True)
class LaneScenario(RangeSensingExperiment):
    """The lane-keeping experiment built from :class:`LaneParameters`."""

    parameters: LaneParameters
    """The parameters everything below was built from."""
    model: Model = field(repr=False)
    """The kinematic bicycle with measurement ``"lane"``."""
    noise_cov: np.ndarray = field(repr=False)
    """``C_w = diag(σ_v², σ_v², σ_ψ̇²)`` of the held noise."""
    bias_set: Ellipsoid = field(repr=False)
    """``E(0, d_max²)``, the steering-offset bound."""
    initial_set: GaussianSet = field(repr=False)
    """``(E(start, diag(b², b², 0)), diag(σ_p0², σ_p0², σ_ψ0²))``."""
    inputs: np.ndarray = field(repr=False)
    """The steering angles, shape ``(len(steering_deg), 1)``."""
    measurement_noise_cov: np.ndarray = field(repr=False)
    """``R = diag(σ_Y², σ_ψ²)``."""
    wall: Walls = field(repr=False)
    """The right and the left lane marking."""
    name: str = "lane"
    """What figures and logs call the scenario."""
    sensor_name: str = "lane"
    """The model's measurement function the sensor reads."""
    position_indices: tuple[int, int] = (0, 1)
    """State coordinates of the position ``(X, Y)``."""
    heading_index: int = 2
    """State coordinate of the heading ``ψ``."""
    controllers: tuple[str, ...] = ("sets-of-densities", "ekf", "ekf-margin")
    """The registered controllers a run or campaign compares by default."""
    figure: FigureStyle = field(default_factory=lambda: FigureStyle(
        bias_scale=180.0 / np.pi, bias_label="steering offset [°]"), repr=False)
    """Degrees in the bias panel."""

    @property
    def safety_distance(self) -> float:
        """``s``."""
        return self.parameters.safety_distance

    @property
    def measurement_period(self) -> int:
        """The lane sensor measures every step."""
        return 1

    @property
    def ekf_bias_sigma(self) -> float:
        """σ_b of the EKF baselines' offset random walk per step."""
        return self.parameters.ekf_bias_walk_factor * self.parameters.offset_bound

    @property
    def measurement_bias_shape(self) -> np.ndarray:
        """``R_s = diag(e_max², 0)``: the lateral sensor bias bound."""
        return np.diag([self.parameters.sensor_bias_bound**2, 0.0])

    @property
    def ekf_measurement_noise_cov(self) -> np.ndarray:
        """``R + diag(e_max²/3, 0)``: the EKF treats the bias as extra white noise."""
        return self.measurement_noise_cov + self.measurement_bias_shape / 3.0

    @property
    def structured(self) -> bool:
        """Whether the set filter carries the steering offset as a constant."""
        return self.parameters.steering_model == "constant"

    def set_filter(self, **options: Any) -> SetOfDensitiesFilter | StructuredSetFilter:
        """The set-of-densities filter of the car.

        Parameters
        ----------
        **options
            Keyword arguments of the filter (``gain``, ``lam``, ``inflate``, ...); the
            lateral sensor's bias bound is its ``measurement_bias`` unless given.

        Returns
        -------
        SetOfDensitiesFilter or StructuredSetFilter
            With ``steering_model="per-step"`` the paper's filter; with ``"constant"``
            the structured filter with ``Constant(Box([0], [d_max]), learn=...)``.

        Raises
        ------
        TypeError
            For an option the filter does not take, or one this method sets.
        """
        if not self.structured:
            return super().set_filter(**options)
        check_options(options, StructuredSetFilter, "set filter",
                      taken=("model", "initial_set", "noise_cov", "errors",
                             "measurement_noise", "parameters"))
        options.setdefault("measurement_bias", {self.sensor_name: self.measurement_bias_shape})
        par = self.parameters
        offset = Constant(Box([0.0], [par.offset_bound]), learn=bool(par.learn_constants))
        return StructuredSetFilter(self.model, self.initial_set, self.noise_cov, offset,
                                   {self.sensor_name: self.measurement_noise_cov}, **options)

    def bias_jump(self, settings: object = None) -> tuple[int, int]:
        """One piece for any run length: the steering offset is constant over a run.

        Parameters
        ----------
        settings : object, optional
            Ignored (the offset never jumps).

        Returns
        -------
        tuple of int
            ``(10**9, 10**9)``.
        """
        return (10**9, 10**9)

    def plant(self, settings: object = None) -> DriftingSensorPlant:
        """The true car: a constant steering offset per run, the drifting lateral sensor.

        Parameters
        ----------
        settings : object, optional
            Unused (the offset never jumps).

        Returns
        -------
        DriftingSensorPlant
            A new plant with ``sensors``.
        """
        par = self.parameters
        return DriftingSensorPlant(self.model, self.initial_set, self.noise_cov, self.bias_set,
                                   self.sensors, self.bias_jump(settings),
                                   par.sensor_bias_bound, par.sensor_bias_walk, self.sensor_name)

    def problem(self, horizon: int | None = None, use: str = "set", kappa: float = 0.0,
                **options: object) -> PlanningProblem:
        """Keep the safety distance to the markings, head along the lane.

        Parameters
        ----------
        horizon : int, optional
            ``N`` (default: the parameters' ``horizon``).
        use : {"set", "mean"}, optional
            Which ellipsoid the wall-following reward measures.
        kappa : float, optional
            Its κ-σ stochastic margin, ``>= 0``.
        **options
            Further :class:`~formulations.planning.PlanningProblem` fields.

        Returns
        -------
        PlanningProblem
            The wall-following reward (heading along the lane, the parameters'
            heading cap) as stage and terminal reward over the steering grid.
        """
        check_options(options, PlanningProblem, "PlanningProblem",
                      taken=("model", "noise_cov", "bias_set", "horizon", "stage_reward",
                             "terminal_reward", "inputs", "input_bounds"))
        par = self.parameters
        reward = WallFollowingReward(
            wall=self.wall, safety_distance=par.safety_distance, alpha=par.alpha,
            heading_cap=par.heading_cap_deg * _DEG, use=use, kappa=kappa)  # type: ignore[arg-type]
        return PlanningProblem(model=self.model, noise_cov=self.noise_cov,
                               bias_set=self.bias_set,
                               horizon=par.horizon if horizon is None else horizon,
                               stage_reward=reward, terminal_reward=reward, inputs=self.inputs,
                               input_bounds=(self.inputs.min(axis=0), self.inputs.max(axis=0)),
                               **options)  # type: ignore[arg-type]


def lane_scenario(**overrides: object) -> LaneScenario:
    """The lane-keeping scenario with any :class:`LaneParameters` overridden.

    Parameters
    ----------
    **overrides
        Fields of :class:`LaneParameters` (radians for angles).

    Returns
    -------
    LaneScenario
        The markings (half-planes ``Y ≤ −half_width`` and ``Y ≥ half_width``), the
        bicycle model and the noise, bounds, initial set and steering grid of the
        parameters.

    Raises
    ------
    TypeError
        For a keyword that is not a parameter name.
    ValueError
        For a parameter value :class:`LaneParameters` rejects.
    """
    par = parameters_from(LaneParameters, overrides, "lane")
    initial = planar_pose_set(par.start, par.initial_bound_position,
                              par.initial_sigma_position, par.initial_sigma_heading)
    return LaneScenario(
        parameters=par, model=bicycle_model(par.speed, par.wheelbase, par.dt, par.substeps),
        noise_cov=np.diag([par.velocity_sigma**2] * 2 + [par.yaw_rate_sigma**2]),
        bias_set=Ellipsoid([0.0], [[par.offset_bound**2]]), initial_set=initial,
        inputs=(np.asarray(par.steering_deg, dtype=float) * _DEG).reshape(-1, 1),
        measurement_noise_cov=np.diag([par.lateral_sigma**2, par.heading_sigma**2]),
        wall=Walls([HalfPlane([0.0, 1.0], -par.half_width),
                    HalfPlane([0.0, -1.0], -par.half_width)]))


lane_scenario.parameter_type = LaneParameters  # type: ignore[attr-defined]

#: The lane preset: the defaults of :class:`LaneParameters` with the steering offset a
#: learned constant the planner carries, 120 steps (30 s).
PRESETS = {"lane": ScenarioPreset(lane_scenario,
                                  {"steering_model": "constant", "learn_constants": True},
                                  {"steps": 120, "plan_error_states": True})}
