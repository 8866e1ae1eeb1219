"""Metrics of one closed-loop run: safety, estimation consistency, smoothness, speed."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from setnmpc.errors import InvalidInputError
from setnmpc.validation import as_real

if TYPE_CHECKING:
    from ._log import ClosedLoopLog

#: Metric names in the order campaigns write them.
METRIC_NAMES = ("steps", "crash", "crash_step", "violation", "violation_steps",
                "deep_violation", "deep_violation_steps", "min_distance", "mean_distance",
                "input_variation", "heading_variation", "containment_rate",
                "estimate_lost_step", "mean_plan_seconds", "goal_step")

#: Metrics that only a scenario with a goal has: an empty cell (``None``) otherwise, and
#: absent from the ``runs.csv`` of campaigns made before they existed.
OPTIONAL_METRICS = ("goal_step",)

#: Units of the metrics in the scenario's units (metres, radians, seconds for the
#: shipped scenarios); ``runs.csv`` headers carry them as ``name [unit]``.
METRIC_UNITS = {"min_distance": "m", "mean_distance": "m",
                "input_variation": "input units", "heading_variation": "rad",
                "containment_rate": "fraction", "mean_plan_seconds": "s"}


def run_metrics(log: ClosedLoopLog, deep_kappa: float = 3.0
                ) -> dict[str, float | int | bool | None]:
    """Metrics of one run.

    * ``crash`` — the true position reached the wall (``d ≤ 0``); ``crash_step``
      when (−1 if never).
    * ``violation_steps`` — steps with the true distance below the safety distance
      ``s``; ``violation`` if any.
    * ``deep_violation_steps`` — steps with ``d < s − κσ`` (``κ = deep_kappa``), ``σ`` the
      controller's own standard deviation along the wall normal: a violation its
      own uncertainty model cannot explain. ``deep_violation`` if any.
    * ``min_distance``, ``mean_distance`` of the true position over the run.
    * ``input_variation = Σ|u_{k+1} − u_k|`` (summed over the input's components) and
      ``heading_variation = Σ|φ_{k+1} − φ_k|`` of the true heading (path smoothness;
      0 for a scenario without ``heading_index``).
    * ``containment_rate`` — fraction of steps whose true position lies in the
      estimated mean set ⊕ its 3σ ellipse.
    * ``estimate_lost_step`` — the filter step at which the set-of-densities
      estimate left its validity limits (:class:`setnmpc.EstimateLost`), −1 if never.
    * ``mean_plan_seconds`` — wall-clock time per plan.
    * ``goal_step`` — for a scenario with a goal (``log.goal``), the first time ``k``
      with ``‖Pos x_k − goal‖ ≤ goal_radius`` (the time to the goal in steps), −1
      if never; ``None`` for a scenario without a goal.

    Parameters
    ----------
    log : ClosedLoopLog
        The run.
    deep_kappa : float
        ``κ`` of the deep-violation threshold ``s − κσ`` (default 3).

    Returns
    -------
    dict of str to float, int or bool
        The metrics above, plus ``steps`` (the run's number of inputs); the
        distances are those after the start (``k ≥ 1``) when the run has any.

    Raises
    ------
    InvalidInputError
        If ``deep_kappa`` is not a finite number ``>= 0`` (an
        :class:`~setnmpc.InvalidTypeError` for a non-number), or ``log`` holds no
        distance (a run of no step: ``argument="log"``).
    """
    deep_kappa = as_real(deep_kappa, "deep_kappa", minimum=0.0)
    if not len(log.true_distances):
        raise InvalidInputError("log has no distances: metrics need a run of at least the "
                                "start state", argument="log")
    d = np.asarray(log.true_distances[1:]) if len(log.true_distances) > 1 else \
        np.asarray(log.true_distances)
    sigma = np.asarray(log.normal_sigmas[1:]) if len(log.normal_sigmas) > 1 else \
        np.asarray(log.normal_sigmas)
    s = log.safety_distance
    below = d < s
    deep = d < s - deep_kappa * sigma
    u = np.asarray(log.inputs, dtype=float).reshape(len(log.inputs), -1)
    heading = (np.zeros(1) if log.heading_index is None
               else np.asarray(log.true_states)[:, log.heading_index])
    crash_at = np.flatnonzero(d <= 0.0)
    return {
        "steps": len(u),
        "crash": bool(log.crashed),
        "crash_step": int(crash_at[0] + 1) if crash_at.size else -1,
        "violation": bool(below.any()),
        "violation_steps": int(below.sum()),
        "deep_violation": bool(deep.any()),
        "deep_violation_steps": int(deep.sum()),
        "min_distance": float(d.min()),
        "mean_distance": float(d.mean()),
        "input_variation": float(np.abs(np.diff(u, axis=0)).sum()) if len(u) > 1 else 0.0,
        "heading_variation": float(np.abs(np.diff(heading)).sum()),
        "containment_rate": float(np.mean(log.contained)),
        "estimate_lost_step": -1 if log.estimate_lost is None else log.estimate_lost.step,
        "mean_plan_seconds": float(np.mean(log.plan_seconds)) if log.plan_seconds else 0.0,
        "goal_step": _goal_step(log),
    }


def _goal_step(log: ClosedLoopLog) -> int | None:
    """``min { k : ‖Pos x_k − g‖ ≤ r }``, −1 if never reached, ``None`` without a goal."""
    if log.goal is None:
        return None
    pos = np.asarray(log.true_states, dtype=float)[:, list(log.position_indices)]
    near = np.flatnonzero(np.linalg.norm(pos - np.asarray(log.goal), axis=1) <= log.goal_radius)
    return int(near[0]) if near.size else -1
