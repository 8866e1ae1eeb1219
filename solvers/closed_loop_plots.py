"""Figures of closed-loop runs: trajectories like the paper's Fig. 3, distances and bias.

:func:`plot_closed_loop` writes two PNG files:

* ``trajectories.png`` — one panel per controller: the true trajectory (solid
  green), the estimate's centre or mean at every step (dots) and, at every
  measurement step, the predicted (dashed) and updated (solid) uncertainty — the
  mean set ``E(c, X)`` for a set-valued estimate (the paper's Fig. 3 a), the
  ``3σ`` position-covariance ellipse for a point estimate such as the EKF's (Fig. 3
  b) — with the wall (hatched), the safety distance (dashed) and a crash marker.
* ``distance_bias.png`` — the true distance to the wall over time per controller,
  and the true steering bias with each controller's bias estimate: the EKF's mean
  ``± 3σ`` band, the set method's bound.

The robot walks metres along the wall and keeps centimetres from it, so the
trajectory panels show ``y`` in centimetres and ``x`` in metres, not to scale.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from formulations.scenarios import Scenario
from setnmpc import Ellipsoid, GaussianSet
from setnmpc.plotting import plot_ellipsoid

from .closed_loop import ClosedLoopLog

_CM = 100.0
"""Centimetres per metre: the factor applied to the wall-normal coordinate ``y``."""
_COLORS = {"sets-of-densities": "tab:blue", "ekf": "tab:red", "ekf-margin": "tab:orange"}
_EXTRA_COLORS = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
_TRUTH_COLOR = "tab:green"
_KAPPA = 3.0
"""Sigmas of the covariance ellipse drawn for a point estimate."""


def plot_closed_loop(logs: Mapping[str, ClosedLoopLog], scenario: Scenario,
                     out_dir: str | Path) -> list[Path]:
    """Write ``trajectories.png`` and ``distance_bias.png`` for closed-loop runs.

    Parameters
    ----------
    logs : mapping of str to ClosedLoopLog
        One run per controller, keyed by the name shown on the panel (e.g. the
        :data:`~solvers.closed_loop.CONTROLLERS`); the panels follow the mapping's order.
    scenario : Scenario
        The scenario the runs were simulated on (its wall and safety distance are drawn).
    out_dir : str or Path
        Folder for the figures; created if missing.

    Returns
    -------
    list of Path
        ``[out_dir/trajectories.png, out_dir/distance_bias.png]``.

    Raises
    ------
    TypeError
        If a value of ``logs`` is not a :class:`~solvers.closed_loop.ClosedLoopLog`.
    ValueError
        If ``logs`` is empty or a log holds no state.

    Notes
    -----
    A log counts as set-valued when any logged mean-set shape is non-zero; its
    panels then show mean sets, otherwise ``3σ`` ellipses of the position covariance.
    Which updated estimate goes with a measurement at step ``k`` is the logged
    estimate at index ``k`` (index 0 is the start).
    """
    from matplotlib.figure import Figure

    _check_logs(logs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    colors = _controller_colors(logs)

    fig = Figure(figsize=(11.0, 0.6 + 2.5 * len(logs)), layout="constrained")
    axes = fig.subplots(len(logs), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    for ax, (name, log) in zip(axes, logs.items(), strict=True):
        _trajectory_panel(ax, name, log, colors[name])
    _set_view(axes, logs, scenario)
    for ax in axes:
        _draw_wall(ax, scenario)
    axes[-1].set_xlabel("x along the wall [m]    (y in cm, x in m: the axes are not to scale; "
                        f"ellipses every {scenario.measurement_period}th step)")
    for ax in axes:
        ax.set_ylabel("y [cm]")
    fig.legend(handles=_trajectory_legend(), loc="outside upper center", ncols=7,
               fontsize="small", frameon=False)
    trajectories = out / "trajectories.png"
    fig.savefig(trajectories, dpi=130)

    fig = Figure(figsize=(11.0, 6.0), layout="constrained")
    dist_ax, bias_ax = fig.subplots(2, 1, sharex=True)
    _distance_panel(dist_ax, logs, scenario, colors)
    _bias_panel(bias_ax, logs, colors)
    bias_ax.set_xlabel("step k")
    distance_bias = out / "distance_bias.png"
    fig.savefig(distance_bias, dpi=130)
    return [trajectories, distance_bias]


def _check_logs(logs: Mapping[str, ClosedLoopLog]) -> None:
    if not isinstance(logs, Mapping) or not logs:
        raise ValueError("logs must be a non-empty mapping of controller name to ClosedLoopLog")
    for name, log in logs.items():
        if not isinstance(log, ClosedLoopLog):
            raise TypeError(f"logs[{name!r}] must be a ClosedLoopLog, got {type(log).__name__}")
        if not log.true_states:
            raise ValueError(f"logs[{name!r}] holds no state (an empty run)")


def _controller_colors(logs: Mapping[str, ClosedLoopLog]) -> dict[str, str]:
    extra = iter(_EXTRA_COLORS * (1 + len(logs) // len(_EXTRA_COLORS)))
    return {name: _COLORS.get(name) or next(extra) for name in logs}


def is_set_valued(log: ClosedLoopLog) -> bool:
    """Whether ``log``'s estimator carries set-valued uncertainty (a non-point mean set)."""
    return any(float(np.trace(shape)) > 0.0 for shape in log.shapes)


def _position_uncertainty(estimate: GaussianSet, set_valued: bool) -> Ellipsoid:
    """The drawn uncertainty in ``(x, y [cm])``: the mean set, or the 3σ covariance ellipse."""
    if set_valued:
        flat = estimate.mean_set.project([0, 1])
    else:
        flat = Ellipsoid(estimate.center[:2], _KAPPA**2 * estimate.cov[:2, :2])
    return flat.affine(np.diag([1.0, _CM]))


def _trajectory_panel(ax: Any, name: str, log: ClosedLoopLog, color: str) -> None:
    truth = np.asarray(log.true_states)
    centers = np.asarray(log.centers)
    set_valued = is_set_valued(log)
    ax.plot(truth[:, 0], _CM * truth[:, 1], color=_TRUTH_COLOR, lw=1.6, zorder=4)
    ax.plot(centers[:, 0], _CM * centers[:, 1], ".", color=color, ms=2.5, zorder=3)
    for k, predicted in zip(log.measured_steps, log.predicted_before_update, strict=True):
        if k >= len(log.centers):
            continue
        updated = GaussianSet(Ellipsoid(log.centers[k], log.shapes[k]), log.covs[k])
        plot_ellipsoid(ax, _position_uncertainty(predicted, set_valued), color=color,
                       ls="--", lw=0.9, zorder=2)
        plot_ellipsoid(ax, _position_uncertainty(updated, set_valued), color=color,
                       ls="-", lw=0.9, zorder=2)
    if log.crashed:
        ax.plot(truth[-1, 0], _CM * truth[-1, 1], "X", color="k", ms=11, zorder=6)
        ax.annotate(f"crash at k = {len(truth) - 1}", (truth[-1, 0], _CM * truth[-1, 1]),
                    xytext=(8, 8), textcoords="offset points", fontsize="small",
                    fontweight="bold")
    kind = "mean sets E(c, X)" if set_valued else f"{_KAPPA:g}σ covariance ellipses"
    m = log.metrics()
    ax.set_title(f"{name}: {kind} — min distance {_CM * m['min_distance']:.1f} cm, "
                 f"{m['violation_steps']} steps below s", loc="left", fontsize="medium")


def _trajectory_legend() -> list[Any]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    return [Line2D([], [], color=_TRUTH_COLOR, lw=1.6, label="true trajectory"),
            Line2D([], [], color="0.3", ls="none", marker=".", label="estimate centre / mean"),
            Line2D([], [], color="0.3", ls="--", lw=0.9, label="predicted"),
            Line2D([], [], color="0.3", ls="-", lw=0.9, label="after measurement"),
            Patch(facecolor="0.85", edgecolor="0.4", hatch="///", label="wall"),
            Line2D([], [], color="k", ls="--", lw=1.0, label="safety distance"),
            Line2D([], [], color="k", ls="none", marker="X", label="crash")]


def _set_view(axes: Any, logs: Mapping[str, ClosedLoopLog], scenario: Scenario) -> None:
    """Common limits: everything drawn plus a strip of wall below ``y = 0``."""
    pts = np.vstack([np.vstack([np.asarray(log.true_states)[:, :2],
                                np.asarray(log.centers)[:, :2]]) for log in logs.values()])
    x_lo, x_hi = float(pts[:, 0].min()), float(pts[:, 0].max())
    pad = 0.03 * max(x_hi - x_lo, 0.1)
    y_hi = max(float(pts[:, 1].max()), 2.0 * scenario.safety_distance)
    axes[0].set_xlim(x_lo - pad, x_hi + pad)
    # Ellipses are clipped rather than widening the view.
    axes[0].set_ylim(-0.025 * _CM, 1.2 * y_hi * _CM)


def _draw_wall(ax: Any, scenario: Scenario) -> None:
    """Hatch the wall and draw the safety-distance curve, for any wall shape.

    Both come from the wall's exact point distance on a grid over the view, so
    polygons, segments and unions are drawn as faithfully as the half-plane.
    """
    (x_lo, x_hi), (y_lo, y_hi) = ax.get_xlim(), ax.get_ylim()
    gx, gy = np.meshgrid(np.linspace(x_lo, x_hi, 300), np.linspace(y_lo, y_hi, 300) / _CM)
    dist = np.asarray(scenario.wall.distance_to(np.column_stack([gx.ravel(), gy.ravel()])))
    dist = dist.reshape(gx.shape)
    ax.contourf(gx, _CM * gy, dist, levels=[-1.0, 1e-12], colors=["0.85"], hatches=["///"],
                zorder=1)
    ax.contour(gx, _CM * gy, dist, levels=[scenario.safety_distance], colors="k",
               linestyles="--", linewidths=1.0, zorder=1)
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(y_lo, y_hi)


def _distance_panel(ax: Any, logs: Mapping[str, ClosedLoopLog], scenario: Scenario,
                    colors: Mapping[str, str]) -> None:
    for name, log in logs.items():
        d = _CM * np.asarray(log.true_distances)
        ax.plot(np.arange(len(d)), d, color=colors[name], lw=1.3, label=name)
        if log.crashed:
            ax.plot(len(d) - 1, d[-1], "X", color="k", ms=9)
    ax.axhline(_CM * scenario.safety_distance, color="k", ls="--", lw=1.0,
               label=f"safety distance s = {_CM * scenario.safety_distance:g} cm")
    ax.axhspan(-100.0, 0.0, facecolor="0.85", edgecolor="0.4", hatch="///", lw=0)
    top = max(float(np.max(log.true_distances)) for log in logs.values())
    ax.set_ylim(-0.6, 1.1 * _CM * top)
    ax.set_ylabel("true distance to wall [cm]")
    ax.legend(loc="upper right", ncols=2, fontsize="small")
    ax.set_title("Distance of the true position to the wall", loc="left", fontsize="medium")


def _bias_panel(ax: Any, logs: Mapping[str, ClosedLoopLog], colors: Mapping[str, str]) -> None:
    deg = 180.0 / np.pi
    truth_log = max(logs.values(), key=lambda log: len(log.true_bias))
    true_bias = deg * np.asarray(truth_log.true_bias)
    if true_bias.size:
        k = np.arange(true_bias.size + 1)
        ax.step(k, np.append(true_bias, true_bias[-1]), where="post", color="k", lw=1.6,
                label="true steering bias", zorder=5)
    point_styles = iter(["-", "-.", ":", (0, (5, 1))] * len(logs))
    for name, log in logs.items():
        est = deg * np.asarray(log.bias_estimates)
        k = np.arange(len(est))
        lo, hi = est[:, 0] - est[:, 1], est[:, 0] + est[:, 1]
        if is_set_valued(log):
            ax.fill_between(k, lo, hi, color=colors[name], alpha=0.12, lw=0)
            ax.plot(k, hi, color=colors[name], ls="--", lw=1.2, label=f"{name}: bias bound")
            ax.plot(k, lo, color=colors[name], ls="--", lw=1.2)
        else:
            ax.fill_between(k, lo, hi, color=colors[name], alpha=0.18, lw=0)
            ax.plot(k, est[:, 0], color=colors[name], ls=next(point_styles), lw=1.3,
                    label=f"{name}: EKF d̂ ± 3σ")
    ax.set_ylabel("steering bias [°/step]")
    ax.legend(loc="upper right", ncols=2, fontsize="small")
    ax.set_title("Steering bias: truth, EKF estimates (mean ± 3σ), the set method's bound",
                 loc="left", fontsize="medium")
