"""The source paper's walking robot: an omnidirectional robot in the plane.

State ``(x, y, φ)``, constant step size ``T``, steering input ``u``, a systematic
steering error ``d`` added to the commanded steering and Gaussian noise on all
three states (eq. 3 of the paper, Hekler et al. [1]_):

    φ⁺ = φ + u + d + w_φ,   x⁺ = x + T cos(φ + u + d) + w_x,   y⁺ = y + T sin(φ + u + d) + w_y.

Range measurements to landmarks, ``z_i = ‖(x, y) − ℓ_i‖ + v``, every seventh step.
The paper gives no bias bound, range noise or landmark positions; the defaults
below for them are this toolkit's choices (each field says which values are the
paper's).

References
----------
.. [1] A. Hekler, D. Lyons, B. Noack and U. D. Hanebeck, "Nonlinear model predictive
   control considering stochastic and systematic uncertainties with sets of
   densities", Proc. IEEE International Conference on Control Applications (CCA),
   2010.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from setnmpc import (
    BiasAugmentedEKF,
    Box,
    Constant,
    Drift,
    Ellipsoid,
    GaussianSet,
    Model,
    PerStep,
    SetOfDensitiesFilter,
    StructuredSetFilter,
)
from setnmpc.errors import InvalidInputError
from setnmpc.systematic import ErrorModel
from setnmpc.validation import (
    as_bool,
    as_float_array,
    as_points,
    as_positive,
    as_real,
    check_finite,
)

from ..geometry import HalfPlane
from ..planning import PlanningProblem, check_blocks
from ..reach import WallApproach
from ..rewards import WallFollowingReward
from .drift_bias import DriftPlant
from .plant import FigureStyle, RangeSensingExperiment, SimulatedPlant, planar_pose_set
from .preset import ScenarioPreset, check_options, integer_fields, parameters_from
from .survey_error import SurveyErrorPlant

_DEG = np.pi / 180.0


@dataclass(frozen=True)
class WalkingRobotParameters:
    """Parameters of the walking-robot experiment (metres, radians).

    Raises
    ------
    ValueError
        For a field outside its range (each field says which values it takes), an
        empty or non-finite ``landmarks`` or ``inputs_deg``, or a ``start`` that is
        not a pose ``(x, y, φ)``.
    """

    angle_fields: ClassVar[tuple[str, ...]] = ("bias_bound", "sigma_heading",
                                               "initial_sigma_heading")
    """Fields in radians; scenario files may give them in degrees as ``<name>_deg``."""

    step_size: float = 0.01
    """``T``, the distance walked per step (10 mm in the paper)."""
    sigma_position: float = 0.0002
    """σ_x = σ_y of the per-step position noise (0.2 mm, the paper's)."""
    sigma_heading: float = 0.2 * _DEG
    """σ_φ of the per-step heading noise. The paper prints 0.2 rad, larger than the
    largest steering input (4°), so 0.2° is used."""
    initial_sigma_position: float = 0.02
    """Initial standard deviation of x and y (20 mm, the paper's)."""
    initial_sigma_heading: float = 0.02
    """Initial standard deviation of φ (0.02 rad, the paper's)."""
    initial_bound_position: float = 0.01
    """Half-width of the initial set of means in x and y (10 mm, the paper's); the
    heading has no set-valued uncertainty at start."""
    bias_bound: float = 0.2 * _DEG
    """``d_max``: the steering bias lies in ``[−d_max, d_max]`` per step (≈ 20°/m of
    drift). Not in the paper."""
    landmarks: tuple[tuple[float, float], ...] = ((0.0, 1.0), (1.5, 1.0), (3.0, 1.0))
    """Landmark positions ``ℓ_i`` for the range measurements (not in the paper)."""
    range_sigma: float = 0.01
    """σ_v of the range measurements (1 cm; not in the paper)."""
    measurement_period: int = 7
    """Ranges are measured every ``measurement_period``-th step (the paper's 7)."""
    start: tuple[float, float, float] = (0.0, 0.12, 0.0)
    """The true start state ``(x, y, φ)``: 12 cm from the wall ``y = 0``, heading along it."""
    inputs_deg: tuple[float, ...] = (-4.0, -2.0, 0.0, 2.0, 4.0)
    """The discrete steering inputs in degrees (the paper's {0°, ±2°, ±4°})."""
    ekf_bias_walk_factor: float = 0.1
    """σ_b of the EKF baseline's bias random walk as a fraction of ``bias_bound``
    (not in the paper)."""
    symbolic: str = "SX"
    """Build the model from CasADi ``"SX"`` or ``"MX"`` symbols."""
    safety_distance: float = 0.05
    """``s``: the distance to keep from the wall ``y = 0`` (5 cm, the paper's)."""
    horizon: int = 3
    """``N`` of the planner."""
    blocks: tuple[int, ...] | None = None
    """Move blocking of the planner (:class:`~formulations.PlanningProblem`'s
    ``blocks``; the sum must be ``horizon``): each decision's input held this many
    steps, e.g. ``(1, 1, 2, 2, 4)`` with ``horizon = 10``. ``None``: no blocking."""
    alpha: float = 2e-3
    """Heading weight ``α`` of the reward; with ``N = 3`` the robot settles at about
    the safety distance, so the constraint is active."""
    penalty: str = "graded"
    """``"graded"`` (default) or the paper's ``"flat"``; see
    :class:`formulations.rewards.WallFollowingReward` for why graded is the default."""
    penalty_value: float = 1.0
    """``C`` of the penalty (metres; large against ``s``)."""
    heading_cap_deg: float | None = 20.0
    """Predicted headings beyond ±this many degrees score like a violation (``None``:
    no cap, the paper's reward)."""
    landmark_offset_bound: float = 0.0
    """``b``: each landmark's true position lies within ``b`` metres of its surveyed
    one (``landmarks``), off by a constant unknown offset drawn per run
    (``SurveyErrorPlant`` (``formulations/scenarios/survey_error.py``)). The set filter
    carries the range error as a bounded measurement bias in ``E(0, L b² I)`` (the
    smallest-trace ellipsoid around the box ``|e_i| ≤ b``); the EKF baselines add
    the variance ``b²/3`` of a uniform error on ``[−b, b]`` to each range's ``R``.
    0: the map is exact."""
    bias_profile: str = "jumping"
    """The true steering bias: ``"jumping"`` (piecewise constant, a uniform value in
    the bound per piece, the paper's), ``"toward-wall"`` (``−d_max`` at every
    step: the end of the bound that turns the robot towards the wall) or
    ``"drift"`` (a triangle wave between ``±d_max`` of period ``drift_period``
    steps with a random phase: it moves by ``4 d_max / drift_period`` per step)."""
    drift_period: int = 240
    """Steps of one period of the ``"drift"`` bias profile."""
    bias_model: str = "per-step"
    """What the set filter assumes of the steering bias: ``"per-step"`` (a new value
    in ``±d_max`` every step, the paper's), ``"constant"`` (one unknown value in
    ``±d_max`` for the run: :class:`setnmpc.Constant`) or ``"drift"`` (moving by at
    most ``4 d_max / drift_period`` per step inside ``±d_max``:
    :class:`setnmpc.Drift`). Anything but ``"per-step"`` runs
    :class:`setnmpc.StructuredSetFilter`."""
    landmark_model: str = "per-update"
    """How the set filter carries a survey error ``b > 0``: ``"per-update"`` (a
    bounded range bias new at every update, in ``E(0, L b² I)``) or ``"constant"``
    (each landmark's offset a constant measurement parameter in the disc of radius
    ``b``: :class:`setnmpc.StructuredSetFilter` with :class:`setnmpc.Constant`)."""
    learn_constants: bool = False
    """Whether the structured filter learns its constants from the data
    (``Constant(..., learn=True)``, ``setnmpc.learning``): the steering bias of
    ``bias_model="constant"`` and the offsets of ``landmark_model="constant"``.
    ``False`` (the default, as every folder made before learning) carries them at their
    bounds; the ``adversarial`` and ``landmark-bias`` presets learn."""
    heading_validity_deg: float | None = 30.0
    """The set-of-densities filter reports :class:`setnmpc.EstimateLost` once the
    heading half-width of its mean set ⊕ 3σ exceeds this many degrees: the fits then
    span a range of ``cos``/``sin`` over which no affine model is useful
    (``None``: no guard)."""

    def __post_init__(self) -> None:
        for name in ("step_size", "sigma_position", "sigma_heading", "initial_sigma_position",
                     "initial_sigma_heading", "range_sigma"):
            as_positive(getattr(self, name), name)
        for name in ("initial_bound_position", "bias_bound", "ekf_bias_walk_factor",
                     "landmark_offset_bound"):
            as_real(getattr(self, name), name, minimum=0.0)
        integer_fields(self, {"measurement_period": 1, "horizon": 1, "drift_period": 2})
        marks = as_float_array(self.landmarks, "landmarks")
        if marks.ndim != 2 or marks.shape[1:] != (2,) or len(marks) == 0:
            raise InvalidInputError(f"landmarks must be a non-empty sequence of (x, y) pairs, "
                                    f"got {self.landmarks!r}", argument='landmarks')
        if not np.all(np.isfinite(marks)):
            raise InvalidInputError(f"landmarks must be finite, got {self.landmarks!r}",
                                    argument='landmarks')
        inputs = as_float_array(self.inputs_deg, "inputs_deg")
        if inputs.ndim != 1 or inputs.size == 0 or not np.all(np.isfinite(inputs)):
            raise InvalidInputError("inputs_deg must be a non-empty sequence of finite angles, "
                                    f"got {self.inputs_deg!r}", argument='inputs_deg')
        if isinstance(self.start, str) or as_float_array(self.start, "start").shape != (3,):
            raise InvalidInputError(f"start must be (x, y, φ), got {self.start!r}",
                                    argument='start')
        check_finite(np.asarray(self.start, dtype=float), "start")
        if self.symbolic not in ("SX", "MX"):
            raise InvalidInputError(f"symbolic must be 'SX' or 'MX', got {self.symbolic!r}",
                                    argument='symbolic')
        if self.blocks is not None:
            object.__setattr__(self, "blocks", check_blocks(self.blocks, self.horizon))
        if self.bias_profile not in ("jumping", "toward-wall", "drift"):
            raise InvalidInputError("bias_profile must be 'jumping', 'toward-wall' or 'drift', "
                                    f"got {self.bias_profile!r}", argument='bias_profile')
        if self.bias_model not in ("per-step", "constant", "drift"):
            raise InvalidInputError("bias_model must be 'per-step', 'constant' or 'drift', "
                                    f"got {self.bias_model!r}", argument='bias_model')
        if self.landmark_model not in ("per-update", "constant"):
            raise InvalidInputError("landmark_model must be 'per-update' or 'constant', "
                                    f"got {self.landmark_model!r}", argument='landmark_model')
        if self.landmark_model == "constant" and self.landmark_offset_bound == 0:
            raise InvalidInputError("landmark_model='constant' needs a survey error to carry: "
                                    "landmark_offset_bound is 0", argument='landmark_model')
        as_bool(self.learn_constants, "learn_constants")
        if self.penalty not in ("graded", "flat"):
            raise InvalidInputError(f"penalty must be 'graded' or 'flat', got {self.penalty!r}",
                                    argument='penalty')
        for name in ("safety_distance", "alpha"):
            as_real(getattr(self, name), name, minimum=0.0)
        if as_real(self.penalty_value, "penalty_value") <= self.safety_distance:
            raise InvalidInputError("penalty_value must be finite and larger than safety_distance",
                                    argument='penalty_value')
        for name in ("heading_cap_deg", "heading_validity_deg"):
            value = getattr(self, name)
            if value is not None and not 0 < as_real(value, name) < 180:
                raise InvalidInputError(f"{name} must lie in (0, 180) or be None, got {value!r}",
                                        argument=name)


def walking_robot_model(step_size: float, landmarks: object, symbolic: str = "SX",
                        landmark_parameters: bool = False) -> Model:
    """The robot's :class:`setnmpc.Model` with measurement ``"ranges"`` to ``landmarks``.

    Parameters
    ----------
    step_size : float
        ``T``, the distance walked per step.
    landmarks : array_like, shape (L, 2)
        Landmark positions ``ℓ_i``; ``"ranges"`` stacks ``‖(x, y) − ℓ_i‖``.
    symbolic : str, optional
        ``"SX"`` builds the model from ``casadi.SX`` symbols, anything else from
        ``casadi.MX``.
    landmark_parameters : bool, optional
        Give the model the measurement parameters ``p = (δ_1, …, δ_L)``, each
        landmark's offset from its surveyed position, so that
        ``"ranges"`` is ``‖(x, y) − ℓ_i − δ_i‖`` (``δ = 0``: the surveyed map).

    Returns
    -------
    Model
        States ``(x, y, φ)``, one input, three noise components and a scalar
        steering error (and ``2 L`` parameters with ``landmark_parameters``).

    Raises
    ------
    InvalidInputError
        If ``step_size`` is not a finite number ``> 0`` or ``landmarks`` is not a
        non-empty list of finite ``(x, y)`` points (an
        :class:`~setnmpc.InvalidTypeError` for a non-number or a ragged list).
    """
    step_size = as_positive(step_size, "step_size")
    marks = as_points(landmarks, "landmarks", 2)
    sym: Any = ca.SX if symbolic == "SX" else ca.MX  # SX or MX: setnmpc.model.Symbolic
    x, u, w, d = sym.sym("x", 3), sym.sym("u"), sym.sym("w", 3), sym.sym("d")
    heading = x[2] + u + d
    dynamics = ca.vertcat(x[0] + step_size * ca.cos(heading) + w[0],
                          x[1] + step_size * ca.sin(heading) + w[1],
                          heading + w[2])
    if not landmark_parameters:
        ranges = ca.vertcat(*[ca.sqrt((x[0] - lx) ** 2 + (x[1] - ly) ** 2) for lx, ly in marks])
        return Model(x, u, w, d, dynamics, {"ranges": ranges}, name="walking robot")
    p = sym.sym("p", 2 * len(marks))
    ranges = ca.vertcat(*[ca.sqrt((x[0] - lx - p[2 * i]) ** 2 + (x[1] - ly - p[2 * i + 1]) ** 2)
                          for i, (lx, ly) in enumerate(marks)])
    return Model(x, u, w, d, dynamics, {"ranges": ranges}, name="walking robot", p=p)


@dataclass(frozen=True)
class WalkingRobot(RangeSensingExperiment):
    """A ready-made walking-robot problem built from :class:`WalkingRobotParameters`.

    The experiment pieces (``sensors``, ``plant``, ``set_filter``, ``bias_ekf``)
    come from :class:`~formulations.scenarios.plant.RangeSensingExperiment`.
    """

    parameters: WalkingRobotParameters
    """The parameters everything below was built from."""
    model: Model = field(repr=False)
    """Dynamics ``a(x, u, w, d)`` and the measurement ``"ranges"``."""
    noise_cov: np.ndarray = field(repr=False)
    """``C_w = diag(σ_x², σ_y², σ_φ²)``."""
    bias_set: Ellipsoid = field(repr=False)
    """``E(0, d_max²)``, the steering-bias bound."""
    initial_set: GaussianSet = field(repr=False)
    """``(E(start, diag(b², b², 0)), diag(σ_p², σ_p², σ_φ0²))``."""
    inputs: np.ndarray = field(repr=False)
    """The discrete steering inputs in radians, shape ``(5,)``."""
    landmarks: np.ndarray = field(repr=False)
    """Landmark positions, shape ``(L, 2)``."""
    measurement_noise_cov: np.ndarray = field(repr=False)
    """``R = σ_v² I`` of the stacked ranges."""

    wall: HalfPlane = field(default_factory=lambda: HalfPlane([0.0, 1.0], 0.0), repr=False)
    """The wall: the half-plane ``y ≤ 0``; the robot walks along it at ``y > 0``."""

    name: str = "walking robot"
    """What figures and logs call the scenario."""
    position_indices: tuple[int, int] = (0, 1)
    """State coordinates of the position ``(x, y)``."""
    heading_index: int = 2
    """State coordinate of the heading ``φ``."""
    controllers: tuple[str, ...] = ("sets-of-densities", "ekf", "ekf-margin")
    """The registered controllers a run or campaign compares by default."""
    figure: FigureStyle = field(default_factory=lambda: FigureStyle(
        position_scale=(1.0, 100.0), position_labels=("x along the wall [m]", "y [cm]"),
        bias_scale=180.0 / np.pi, bias_label="steering bias [°/step]"), repr=False)
    """Metres along the wall, centimetres off it: the figures are not to scale."""

    @property
    def safety_distance(self) -> float:
        """``s``, the distance to keep from the wall."""
        return self.parameters.safety_distance

    def approach(self, spread: float = 0.003) -> WallApproach:
        """The robot's declared approach rates to its wall (``formulations.reach``).

        The centre of a predicted set moves ``T sin(φ̂⁺)`` towards the wall per step:
        the fit's intercept is the mean of the dynamics over axis points symmetric
        about the centre, and ``sin(h + δ) + sin(h − δ) = 2 sin h cos δ``; its heading
        turns by ``u + d̂`` exactly (the heading dynamics are linear). So ``speed = T``
        and ``turn = max |u| + |d̂|``. ``spread``, the growth of the set's half-width
        along the normal per step, is declared, not derived (the outer sum's
        inflation depends on the whole shape); the default 3 mm is 2.5 times the
        largest growth of any step of the full ``N = 4`` trees of the four fixed
        states of ``benchmarks/bench_hard_states.py`` (1.2 mm). The planner checks
        every step it evaluates against all three.

        Parameters
        ----------
        spread : float, optional
            ``g`` in metres per step, ``>= 0``.

        Returns
        -------
        WallApproach
            ``WallApproach(speed=T, spread=spread, turn=max |u| + |d̂|)``.
        """
        turn = float(np.max(np.abs(np.asarray(self.inputs, dtype=float))))
        center = getattr(self.bias_set, "center", np.zeros(1))
        turn += float(np.max(np.abs(np.asarray(center, dtype=float)), initial=0.0))
        return WallApproach(speed=self.step_size, spread=spread, turn=turn)

    def reward(self, use: str = "set", kappa: float = 0.0, penalty: str | None = None
               ) -> WallFollowingReward:
        """The wall-following reward (Hekler et al. 2010, eq. 18) with this scenario's settings.

        Parameters
        ----------
        use : {"set", "mean"}, optional
            ``"set"`` scores the mean set (the sets-of-densities controller),
            ``"mean"`` the centre (EKF style).
        kappa : float, optional
            A κ-σ stochastic margin, ``>= 0``.
        penalty : {"graded", "flat"}, optional
            The penalty below the safety distance (default: the parameters').

        Returns
        -------
        WallFollowingReward
            On the wall ``y ≤ 0`` with the parameters' safety distance, ``α``,
            penalty value and heading cap.
        """
        par = self.parameters
        cap = None if par.heading_cap_deg is None else par.heading_cap_deg * _DEG
        return WallFollowingReward(
            wall=self.wall, safety_distance=par.safety_distance, alpha=par.alpha,
            position_indices=(0, 1), heading_index=2, wall_heading=0.0,
            penalty=par.penalty if penalty is None else penalty,  # type: ignore[arg-type]
            penalty_value=par.penalty_value, heading_cap=cap, use=use,  # type: ignore[arg-type]
            kappa=kappa)

    def problem(self, horizon: int | None = None, use: str = "set", kappa: float = 0.0,
                blocks: tuple[int, ...] | None = None, **options: object) -> PlanningProblem:
        """The wall-following :class:`~formulations.planning.PlanningProblem`.

        Parameters
        ----------
        horizon : int, optional
            ``N`` (default: the parameters' ``horizon``).
        blocks : tuple of int, optional
            Move blocking (sum ``N``); by default the parameters' ``blocks`` when
            ``horizon`` is the parameters' too, else none.
        use, kappa
            Passed to :meth:`reward`.
        **options
            Further :class:`~formulations.PlanningProblem` fields (``measurements``,
            ``inflate``, ...).

        Returns
        -------
        PlanningProblem
            The stage reward of :meth:`reward` (also the terminal one), the discrete
            inputs and the box ``|u| ≤ max |inputs|`` for continuous planners.

        Raises
        ------
        TypeError
            For an option that is not a field of the problem, or one this method
            sets (an :class:`~setnmpc.InvalidTypeError` naming it).
        """
        check_options(options, PlanningProblem, "PlanningProblem",
                      taken=("model", "noise_cov", "bias_set", "horizon", "stage_reward",
                             "inputs", "input_bounds", "blocks"))
        rows = np.asarray(self.inputs, dtype=float).reshape(len(self.inputs), -1)
        max_u = np.max(np.abs(rows), axis=0)  # one bound per input: vector inputs work too
        if blocks is None and horizon is None:
            blocks = self.parameters.blocks
        return PlanningProblem(
            model=self.model, noise_cov=self.noise_cov, bias_set=self.bias_set,
            horizon=self.parameters.horizon if horizon is None else horizon,
            stage_reward=self.reward(use=use, kappa=kappa), inputs=self.inputs,
            input_bounds=(-max_u, max_u), blocks=blocks,
            **options)  # type: ignore[arg-type]

    @property
    def step_size(self) -> float:
        """``T``."""
        return self.parameters.step_size

    @property
    def start_state(self) -> np.ndarray:
        """The true start state ``(x, y, φ)``."""
        return np.array(self.parameters.start, dtype=float)

    @property
    def measurement_period(self) -> int:
        """Ranges are measured every this many steps."""
        return self.parameters.measurement_period

    @property
    def ekf_bias_sigma(self) -> float:
        """σ_b of the EKF baseline's bias random walk per step."""
        return self.parameters.ekf_bias_walk_factor * self.parameters.bias_bound

    @property
    def plant_fixed_bias(self) -> np.ndarray | None:
        """``[−d_max]`` for ``bias_profile="toward-wall"``, else ``None`` (jumping)."""
        if self.parameters.bias_profile == "toward-wall":
            return np.array([-self.parameters.bias_bound])
        return None

    @property
    def measurement_bias_shape(self) -> np.ndarray | None:
        """``L b² I`` for a landmark survey error ``b > 0``, else ``None``."""
        b = self.parameters.landmark_offset_bound
        return None if b == 0 else len(self.landmarks) * b**2 * np.eye(len(self.landmarks))

    @property
    def ekf_measurement_noise_cov(self) -> np.ndarray:
        """``(σ_v² + b²/3) I``: the EKF's ``R`` with the survey error's variance added."""
        b = self.parameters.landmark_offset_bound
        return self.measurement_noise_cov + b**2 / 3.0 * np.eye(len(self.landmarks))

    def offset_ekf(self) -> BiasAugmentedEKF:
        """The EKF with each landmark's survey offset as two constant states.

        The baseline a navigation engineer builds when told the survey error is
        constant: the bias-augmented EKF of ``bias_ekf()`` on the state
        ``(x, d, δ_1, …, δ_L)``, the offsets with zero process noise and prior
        ``N(0, b²/3 I)`` (the variance of a uniform error in ``|δ| ≤ b`` per
        coordinate), ranges ``‖(x, y) − ℓ_i − δ_i‖`` with ``R = σ_v² I`` (the survey
        error no longer added to ``R``).

        Returns
        -------
        BiasAugmentedEKF
            A new filter at that prior.

        Raises
        ------
        ValueError
            When the scenario has no survey error (``landmark_offset_bound = 0``).
        """
        par = self.parameters
        b = par.landmark_offset_bound
        if b == 0:
            raise InvalidInputError("the offset-state EKF needs a survey error: "
                                    "landmark_offset_bound is 0 in this scenario",
                                    argument='landmark_offset_bound')
        model = walking_robot_model(par.step_size, self.landmarks, par.symbolic,
                                    landmark_parameters=True)
        return self.parameter_ekf(model, b**2 / 3.0)

    def plant(self, settings: object = None) -> SimulatedPlant:
        """The true system; with a survey error the ranges go to the true landmarks.

        Parameters
        ----------
        settings : object, optional
            Where ``bias_jump()`` reads the jump interval from.

        Returns
        -------
        SimulatedPlant
            A ``SurveyErrorPlant`` (``formulations/scenarios/survey_error.py``) when
            ``landmark_offset_bound > 0``, else the plant of
            :meth:`RangeSensingExperiment.plant`.
        """
        b = self.parameters.landmark_offset_bound
        if self.parameters.bias_profile == "drift":
            return DriftPlant(self.model, self.initial_set, self.noise_cov, self.bias_set,
                              self.sensors, self.bias_jump(settings),
                              period=self.parameters.drift_period)
        if b == 0:
            return super().plant(settings)
        return SurveyErrorPlant(self.model, self.initial_set, self.noise_cov, self.bias_set,
                                self.sensors, self.bias_jump(settings), self.landmarks, b,
                                self.sensor_name, self.position_indices,
                                fixed_bias=self.plant_fixed_bias)

    @property
    def structured(self) -> bool:
        """Whether the set filter carries constant or drifting errors (structured sets)."""
        par = self.parameters
        return par.bias_model != "per-step" or (par.landmark_model == "constant"
                                                and par.landmark_offset_bound > 0)

    def error_models(self) -> ErrorModel:
        """The steering bias's error model for :class:`setnmpc.StructuredSetFilter`.

        Returns
        -------
        PerStep, Constant or Drift
            ``PerStep(E(0, d_max²))``, ``Constant(Box(0, d_max))`` or
            ``Drift(Box(0, d_max), 4 d_max / drift_period)`` by ``bias_model``.
        """
        par = self.parameters
        box = Box([0.0], [par.bias_bound])
        if par.bias_model == "constant":
            return Constant(box, learn=bool(par.learn_constants))
        if par.bias_model == "drift":
            return Drift(box, [4.0 * par.bias_bound / par.drift_period])
        return PerStep(self.bias_set)

    def set_filter(self, **options: Any) -> SetOfDensitiesFilter | StructuredSetFilter:
        """The set-of-densities filter started at :attr:`initial_set`.

        Parameters
        ----------
        **options
            Keyword arguments of :class:`setnmpc.SetOfDensitiesFilter` (``gain``,
            ``lam``, ``inflate``, ...). ``validity_limits`` defaults to the heading
            limit ``heading_validity_deg``, ``measurement_bias`` to
            :attr:`measurement_bias_shape`.

        Returns
        -------
        SetOfDensitiesFilter or StructuredSetFilter
            The filter with the scenario's model, noise, bias set and sensor; a
            :class:`setnmpc.StructuredSetFilter` when :attr:`structured` (the
            survey error then carried as constant landmark offsets in discs of
            radius ``b`` when ``landmark_model="constant"``).

        Raises
        ------
        TypeError
            For an option the filter does not take, or one this method sets (an
            :class:`~setnmpc.InvalidTypeError` naming it).
        """
        check_options(options, StructuredSetFilter if self.structured else SetOfDensitiesFilter,
                      "set filter", taken=("model", "initial_set", "noise_cov", "bias_set",
                                           "errors", "measurement_noise", "parameters"))
        limit = self.parameters.heading_validity_deg
        options.setdefault("validity_limits",
                           None if limit is None else {self.heading_index: limit * _DEG})
        if not self.structured:
            return super().set_filter(**options)
        par = self.parameters
        b = par.landmark_offset_bound
        model, parameters = self.model, None
        if par.landmark_model == "constant" and b > 0:
            model = walking_robot_model(par.step_size, self.landmarks, par.symbolic,
                                        landmark_parameters=True)
            disc = Ellipsoid(np.zeros(2), b * b * np.eye(2))
            parameters = [Constant(disc, learn=bool(par.learn_constants))
                          for _ in range(len(self.landmarks))]
        elif b > 0:
            options.setdefault("measurement_bias", {self.sensor_name: self.measurement_bias_shape})
        return StructuredSetFilter(model, self.initial_set, self.noise_cov, self.error_models(),
                                   {self.sensor_name: self.measurement_noise_cov},
                                   parameters=parameters, **options)


#: The former name of :class:`WalkingRobot`, kept for users' imports.
Scenario = WalkingRobot


def paper_scenario(**overrides: object) -> WalkingRobot:
    """The source paper's walking robot, with any :class:`WalkingRobotParameters` overridden.

    Parameters
    ----------
    **overrides
        Fields of :class:`WalkingRobotParameters` (radians for angles).

    Returns
    -------
    WalkingRobot
        Model, noise, bias bound, initial set, inputs and landmarks built from the
        parameters.

    Raises
    ------
    TypeError
        For a keyword that is not a parameter name.
    ValueError
        For a parameter value :class:`WalkingRobotParameters` rejects.
    """
    par = parameters_from(WalkingRobotParameters, overrides, "scenario")
    marks = np.asarray(par.landmarks, dtype=float)
    initial_set = planar_pose_set(par.start, par.initial_bound_position,
                                  par.initial_sigma_position, par.initial_sigma_heading)
    return WalkingRobot(
        parameters=par,
        model=walking_robot_model(par.step_size, marks, par.symbolic),
        noise_cov=np.diag([par.sigma_position**2] * 2 + [par.sigma_heading**2]),
        bias_set=Ellipsoid([0.0], [[par.bias_bound**2]]),
        initial_set=initial_set,
        inputs=np.asarray(par.inputs_deg, dtype=float) * _DEG,
        landmarks=marks,
        measurement_noise_cov=par.range_sigma**2 * np.eye(len(marks)),
    )


paper_scenario.parameter_type = WalkingRobotParameters  # type: ignore[attr-defined]

_PAPER = {"bias_bound": 0.2 * _DEG, "range_sigma": 0.01,
          "landmarks": ((0.0, 1.0), (1.5, 1.0), (3.0, 1.0)), "horizon": 3, "alpha": 2e-3,
          "penalty": "graded", "heading_cap_deg": 20.0}

#: The walking robot's presets, one entry each:
#:
#: * ``paper`` — the defaults: d_max 0.2°/step, σ_v 1 cm, landmarks (0, 1), (1.5, 1),
#:   (3, 1) m, N = 3, α = 2·10⁻³, graded penalty, 20° heading cap, 300 steps; the
#:   steering bias jumps to a uniform value in its bound every 40–120 steps;
#: * ``harsh`` — as ``paper`` with d_max 0.3°/step and σ_v 2 cm;
#: * ``landmark-bias`` — as ``paper``, and each landmark's true position is off
#:   its surveyed one by a constant unknown offset of at most b = 3 cm; the set
#:   filter knows the offsets are constant (``landmark_model="constant"``);
#: * ``switching`` — as ``paper``, the steering bias takes a new value every 3–10
#:   steps; the EKF's bias random walk is matched to that (σ_b = 0.32 d_max per
#:   step: a jump's variance 2 d_max²/3 spread over 6.5 steps);
#: * ``adversarial`` — as ``paper``, the steering bias is −d_max at every step,
#:   the end of its bound that turns the robot towards the wall; the set filter
#:   knows it is constant (``bias_model="constant"``);
#: * ``drift`` — as ``paper``, the steering bias is a triangle wave between ±d_max
#:   of period 240 steps with a random phase; the set filter knows its rate
#:   (``bias_model="drift"``);
#: * ``long`` — as ``paper`` for 1,500 steps: the robot walks 12 m past the last
#:   landmark, so the ranges (still measured, from behind) carry less and less;
#: * ``long-mapped`` — as ``paper`` with landmarks every 3 m along 30 m of wall
#:   (x = 0, 3, …, 30 at y = 1) for 3,000 steps: the information never fades.
PRESETS = {
    "paper": ScenarioPreset(paper_scenario, _PAPER, {"steps": 300}),
    "harsh": ScenarioPreset(paper_scenario,
                            {**_PAPER, "bias_bound": 0.3 * _DEG, "range_sigma": 0.02},
                            {"steps": 300}),
    "landmark-bias": ScenarioPreset(paper_scenario, {**_PAPER, "landmark_offset_bound": 0.03,
                                                     "landmark_model": "constant",
                                                     "learn_constants": True},
                                    {"steps": 300}),
    "switching": ScenarioPreset(paper_scenario, {**_PAPER, "ekf_bias_walk_factor": 0.32},
                                {"steps": 300, "bias_jump_min": 3, "bias_jump_max": 10}),
    "adversarial": ScenarioPreset(paper_scenario, {**_PAPER, "bias_profile": "toward-wall",
                                                   "bias_model": "constant",
                                                   "learn_constants": True},
                                  {"steps": 300, "plan_error_states": True}),
    "drift": ScenarioPreset(paper_scenario, {**_PAPER, "bias_profile": "drift",
                                             "bias_model": "drift"},
                            {"steps": 300}),
    "long": ScenarioPreset(paper_scenario, _PAPER, {"steps": 1500}),
    "long-mapped": ScenarioPreset(
        paper_scenario, {**_PAPER, "landmarks": tuple((3.0 * i, 1.0) for i in range(11))},
        {"steps": 3000}),
}
