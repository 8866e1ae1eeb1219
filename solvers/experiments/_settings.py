"""Settings of a closed-loop run: its length and the options of the built-in controllers."""

from __future__ import annotations

from dataclasses import dataclass

from setnmpc.errors import InvalidInputError
from setnmpc.validation import as_bool, as_choice, as_int, as_real


@dataclass(frozen=True)
class ClosedLoopSettings:
    """How a closed-loop run is simulated.

    The controllers' knobs default to each family's one configuration, the point the
    committed rule (``setnmpc select``, ``docs/blind.md``) chooses on the tuning
    frontiers of every scenario: sets of densities with the Kalman gain and
    ``set_kappa = 2.5`` (with learned constants, ``docs/round3.md``; 3 before them),
    the EKFs with a 3.5σ margin. Before round three (issue 31) they were ``set_kappa = 2``
    with the combined gain, ``margin_kappa = 3`` and ``multistage_kappa = 2``
    (``ROUND_TWO_DEFAULTS`` in this module; every folder made then records its values, and
    ``docs/scenarios/*-round2-defaults.toml`` pin them for the documented commands).

    Raises
    ------
    ValueError
        If ``steps`` or ``robust_horizon`` is not an integer ``>= 1``, the bias-jump
        interval is not ``1 <= bias_jump_min <= bias_jump_max`` in integers, a κ or
        ``filter_gain_weight`` is negative or not finite, or ``multistage_aggregate``
        or ``filter_gain`` is not one of its values.
    """

    steps: int = 300
    """Number of control steps."""
    bias_jump_min: int = 40
    """Fewest steps between two jumps of the true systematic error (plants that jump)."""
    bias_jump_max: int = 120
    """Most steps between two jumps of the true systematic error."""
    margin_kappa: float = 3.5
    """``κ`` of the built-in ``ekf-margin`` controller."""
    set_kappa: float = 2.5
    """Stochastic margin of the sets-of-densities controller: its mean sets are
    enlarged by the κ-σ ellipse of the covariance (0 = the paper's reward). With the
    combined gain the mean set is tight and the covariance carries more of the
    uncertainty, so the reward must see it (``docs/filter_stability.md``)."""
    multistage_kappa: float = 3.5
    """``κ`` of the built-in ``multi-stage`` controller: each branch's predicted mean
    keeps a κ-σ margin from the wall."""
    robust_horizon: int = 1
    """Stages of the ``multi-stage`` controller's scenario tree that branch (do-mpc's
    ``n_robust``)."""
    multistage_aggregate: str = "mean"
    """How the ``multi-stage`` controller combines a stage's branches: ``"mean"``
    (equal scenario weights, do-mpc's default) or ``"worst"``."""
    distance: str = "auto"
    """Distance method inside the planner (any exact or approximate method)."""
    measurement_aware: bool = False
    """Apply the scenario's scheduled measurement updates to the predicted sets."""
    stop_on_crash: bool = True
    """End a run when the true position reaches a wall."""
    stop_on_estimate_lost: bool = True
    """Halt (end the run) when the controller's estimator reports
    :class:`setnmpc.EstimateLost`: its sets no longer mean anything, and a robot that
    no longer knows where it is stops. Estimators without a validity check (the
    EKF) never report it."""
    filter_gain: str = "kalman"
    """Gain of the set-of-densities filter: ``"kalman"`` (the paper's; default, the one
    configuration's) or ``"combined"`` (minimises ``C' + λ X'``, keeps the mean set
    small)."""
    filter_gain_weight: float = 1.0
    """``λ`` of the combined gain."""
    filter_inflate: bool = True
    """Inflate the filter's mean set by the fit residuals (keeps it an enclosure)."""
    plan_error_states: bool = False
    """The sets-of-densities planner predicts the structured filter's error states: a
    constant (learned or not) keeps its set and its correlation with the state through
    the horizon, a drift grows by its rate (``formulations.error_states``; the
    ``adversarial`` and ``lane`` presets do; ``drift`` does not: a drift's box is its
    per-step bound, so carrying it buys nothing). ``False`` (the default, as every
    folder made before error states): every systematic error is re-drawn from its
    bound at each predicted step, the paper's planner."""

    def __post_init__(self) -> None:
        from solvers.distance import backend_names, exact_methods

        as_int(self.steps, "steps", minimum=1)
        as_int(self.bias_jump_min, "bias_jump_min", minimum=1)
        as_int(self.bias_jump_max, "bias_jump_max", minimum=1)
        if self.bias_jump_min > self.bias_jump_max:
            raise InvalidInputError("bias_jump_min and bias_jump_max must be integers with "
                                    f"1 <= min <= max, got {self.bias_jump_min!r}, "
                                    f"{self.bias_jump_max!r}", argument="bias_jump_min")
        as_int(self.robust_horizon, "robust_horizon", minimum=1)
        as_choice(self.multistage_aggregate, "multistage_aggregate", ("mean", "worst"))
        for name in ("margin_kappa", "set_kappa", "filter_gain_weight", "multistage_kappa"):
            as_real(getattr(self, name), name, minimum=0.0)
        as_choice(self.filter_gain, "filter_gain", ("kalman", "combined"))
        as_choice(self.distance, "distance",
                  tuple(exact_methods()) + tuple(backend_names(exact=False)))
        for name in ("measurement_aware", "stop_on_crash", "stop_on_estimate_lost",
                     "filter_inflate", "plan_error_states"):
            as_bool(getattr(self, name), name)


#: The controllers' knobs as they defaulted before round three (issue 31), which the
#: folders made then were simulated with.
ROUND_TWO_DEFAULTS: dict[str, object] = {"set_kappa": 2.0, "filter_gain": "combined",
                                         "margin_kappa": 3.0, "multistage_kappa": 2.0}
