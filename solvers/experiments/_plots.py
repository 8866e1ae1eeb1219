"""Figures of closed-loop runs: trajectories like the paper's Fig. 3, distances and bias.

Any scenario: the position is ``state[log.position_indices]``, the walls are
drawn from their exact point distance, and units and view come from the
scenario's optional ``figure`` (:class:`formulations.scenarios.FigureStyle`).

:func:`plot_closed_loop` writes two PNG files:

* ``trajectories.png`` — one panel per controller: the true trajectory (solid
  green), the estimate's centre or mean at every step (dots) and, at every
  measurement step, the predicted (dashed) and updated (solid) uncertainty — the
  mean set ``E(c, X)`` for a set-valued estimate (the paper's Fig. 3 a), the
  ``3σ`` position-covariance ellipse for a point estimate such as the EKF's (Fig. 3
  b) — with the walls and obstacles (hatched), the safety distance (dashed) and a
  crash marker.
* ``distance_bias.png`` — the true distance to the walls over time per controller,
  and the true systematic error with each controller's estimate: the EKF's mean
  ``± 3σ`` band, the set method's bound (one curve per component).

A style may scale the two position axes differently (a robot that walks metres
along a wall and keeps centimetres from it draws them not to scale).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from formulations.moving import is_moving, wall_at
from formulations.scenarios import FigureStyle
from setnmpc import Ellipsoid, Ellipsotope, GaussianSet
from setnmpc.errors import InvalidInputError, InvalidTypeError
from setnmpc.plotting import plot_ellipsoid

if TYPE_CHECKING:
    from ._log import ClosedLoopLog

_CM = 100.0
"""Centimetres per metre: distances are drawn in cm."""
_COLORS = {"sets-of-densities": "tab:blue", "ekf": "tab:red", "ekf-margin": "tab:orange"}
_EXTRA_COLORS = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
_TRUTH_COLOR = "tab:green"
_KAPPA = 3.0
"""Sigmas of the covariance ellipse drawn for a point estimate."""


def plot_closed_loop(logs: Mapping[str, ClosedLoopLog], scenario: Any,
                     out_dir: str | Path) -> list[Path]:
    """Write ``trajectories.png`` and ``distance_bias.png`` for closed-loop runs.

    Parameters
    ----------
    logs : mapping of str to ClosedLoopLog
        One run per controller, keyed by the name shown on the panel; the panels
        follow the mapping's order.
    scenario : Scenario
        The scenario the runs were simulated on (its walls, safety distance and
        ``figure`` style are used).
    out_dir : str or Path
        Folder for the figures; created if missing.

    Returns
    -------
    list of Path
        ``[out_dir/trajectories.png, out_dir/distance_bias.png]``.

    Raises
    ------
    TypeError
        If a value of ``logs`` is not a :class:`~solvers.experiments.ClosedLoopLog`.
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
    style = _style(scenario)

    if style.equal_aspect:  # a map: panels side by side, one metre as long on both axes
        fig = Figure(figsize=(0.6 + 4.4 * len(logs), 4.4), layout="constrained")
        axes = fig.subplots(1, len(logs), sharex=True, sharey=True, squeeze=False)[0, :]
    else:
        fig = Figure(figsize=(11.0, 0.6 + 2.5 * len(logs)), layout="constrained")
        axes = fig.subplots(len(logs), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    for ax, (name, log) in zip(axes, logs.items(), strict=True):
        _trajectory_panel(ax, name, log, colors[name], style)
    _set_view(axes, logs, scenario, style)
    steps = max(len(log.true_states) for log in logs.values()) - 1
    for ax in axes:
        _draw_wall(ax, scenario, style, steps)
        _draw_goal(ax, scenario, style)
        if style.equal_aspect:
            ax.set_aspect("equal", adjustable="box")
    scaled = style.position_scale[0] != style.position_scale[1]
    axes[-1].set_xlabel(style.position_labels[0] + ("    (the axes are not to scale; "
                                                    if scaled else "    (")
                        + "ellipses at the measurement steps)")
    for ax in axes[:1] if style.equal_aspect else axes:
        ax.set_ylabel(style.position_labels[1])
    if style.equal_aspect:
        for ax in axes[1:]:
            ax.set_xlabel(style.position_labels[0])
    fig.legend(handles=_trajectory_legend(), loc="outside upper center", ncols=7,
               fontsize="small", frameon=False)
    trajectories = out / "trajectories.png"
    fig.savefig(trajectories, dpi=130)

    fig = Figure(figsize=(11.0, 6.0), layout="constrained")
    dist_ax, bias_ax = fig.subplots(2, 1, sharex=True)
    _distance_panel(dist_ax, logs, scenario, colors)
    _bias_panel(bias_ax, logs, colors, style)
    bias_ax.set_xlabel("step k")
    distance_bias = out / "distance_bias.png"
    fig.savefig(distance_bias, dpi=130)
    return [trajectories, distance_bias]


def _check_logs(logs: Mapping[str, ClosedLoopLog]) -> None:
    if not isinstance(logs, Mapping) or not logs:
        raise InvalidInputError("logs must be a non-empty mapping of controller name to "
                                "ClosedLoopLog",
                                argument='logs')
    for name, log in logs.items():
        # duck-typed: importing ClosedLoopLog here would close a circle with its plot()
        if not any(c.__name__ == "ClosedLoopLog" for c in type(log).__mro__):
            raise InvalidTypeError(f"logs[{name!r}] must be a ClosedLoopLog, got "
                                   f"{type(log).__name__}",
                                   argument='logs')
        if not log.true_states:
            raise InvalidInputError(f"logs[{name!r}] holds no state (an empty run)",
                                    argument='logs')


def _controller_colors(logs: Mapping[str, ClosedLoopLog]) -> dict[str, str]:
    extra = iter(_EXTRA_COLORS * (1 + len(logs) // len(_EXTRA_COLORS)))
    return {name: _COLORS.get(name) or next(extra) for name in logs}


def is_set_valued(log: ClosedLoopLog) -> bool:
    """Whether ``log``'s estimator carries set-valued uncertainty (a non-point mean set)."""
    return any(float(np.trace(shape)) > 0.0 for shape in log.shapes)


def _style(scenario: Any) -> FigureStyle:
    style = getattr(scenario, "figure", None)
    return style if isinstance(style, FigureStyle) else FigureStyle()


def _position_uncertainty(estimate: GaussianSet, set_valued: bool, idx: list[int],
                          scale: np.ndarray) -> Ellipsoid | Ellipsotope:
    """The drawn uncertainty, scaled: the exact mean set (an ellipsoid or a structured
    ellipsotope), or the 3σ covariance ellipse."""
    if set_valued:
        flat = estimate.mean_set.project(idx)
    else:
        flat = Ellipsoid(estimate.center[idx], _KAPPA**2 * estimate.cov[np.ix_(idx, idx)])
    return flat.affine(np.diag(scale))


def _scaled_path(log: ClosedLoopLog, states: list[np.ndarray], style: FigureStyle
                 ) -> np.ndarray:
    return np.asarray(states)[:, list(log.position_indices)] * np.asarray(style.position_scale)


def plot_log(log: ClosedLoopLog, ax: Any = None, style: FigureStyle | None = None,
             color: str = "tab:blue") -> Any:
    """One run's panel (see :meth:`ClosedLoopLog.plot`); returns the Axes."""
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(8.0, 3.5), layout="constrained").subplots()
    _trajectory_panel(ax, log.controller, log, color, style or FigureStyle())
    return ax


def _trajectory_panel(ax: Any, name: str, log: ClosedLoopLog, color: str,
                      style: FigureStyle) -> None:
    truth = _scaled_path(log, log.true_states, style)
    centers = _scaled_path(log, log.centers, style)
    set_valued = is_set_valued(log)
    idx, scale = list(log.position_indices), np.asarray(style.position_scale, dtype=float)
    ax.plot(truth[:, 0], truth[:, 1], color=_TRUTH_COLOR, lw=1.6, zorder=4)
    ax.plot(centers[:, 0], centers[:, 1], ".", color=color, ms=2.5, zorder=3)
    exact = len(log.updated_after_measurement) == len(log.predicted_before_update)
    for i, (k, predicted) in enumerate(zip(log.measured_steps, log.predicted_before_update,
                                           strict=True)):
        if k >= len(log.centers):
            continue
        updated = (log.updated_after_measurement[i] if exact else
                   GaussianSet(Ellipsoid(log.centers[k], log.shapes[k]), log.covs[k]))
        plot_ellipsoid(ax, _position_uncertainty(predicted, set_valued, idx, scale),
                       color=color, ls="--", lw=0.9, zorder=2)
        plot_ellipsoid(ax, _position_uncertainty(updated, set_valued, idx, scale),
                       color=color, ls="-", lw=0.9, zorder=2)
    if log.crashed:
        ax.plot(truth[-1, 0], truth[-1, 1], "X", color="k", ms=11, zorder=6)
        ax.annotate(f"crash at k = {len(truth) - 1}", (truth[-1, 0], truth[-1, 1]),
                    xytext=(8, 8), textcoords="offset points", fontsize="small",
                    fontweight="bold")
    structured = any(isinstance(s.mean_set, Ellipsotope) for s in log.predicted_before_update)
    kind = ("structured mean sets c + Gξ + ΣLv" if structured else "mean sets E(c, X)"
            ) if set_valued else f"{_KAPPA:g}σ covariance ellipses"
    m: dict[str, Any] = log.metrics()
    goal = "" if m["goal_step"] is None else (
        f", goal at k = {m['goal_step']}" if m["goal_step"] >= 0 else ", goal not reached")
    title = (f"{name}: {kind} — min distance {_CM * m['min_distance']:.1f} cm, "
             f"{m['violation_steps']} steps below s{goal}")
    if style.equal_aspect:  # narrow map panels: the kind of set on a line of its own
        title = title.replace(" — ", "\n", 1)
    ax.set_title(title, loc="left", fontsize="medium")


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


def _set_view(axes: Any, logs: Mapping[str, ClosedLoopLog], scenario: Any,
              style: FigureStyle) -> None:
    """Common limits: the style's view, or everything drawn plus a strip of wall around it."""
    scale = np.asarray(style.position_scale, dtype=float)
    if style.view is not None:
        (x_lo, x_hi), (y_lo, y_hi) = style.view
        axes[0].set_xlim(scale[0] * x_lo, scale[0] * x_hi)
        axes[0].set_ylim(scale[1] * y_lo, scale[1] * y_hi)
        return
    pts = np.vstack([np.vstack([_scaled_path(log, log.true_states, style),
                                _scaled_path(log, log.centers, style)])
                     for log in logs.values()]) / scale
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = np.maximum(0.03 * (hi - lo), 2.0 * float(scenario.safety_distance))
    # Ellipses are clipped rather than widening the view.
    axes[0].set_xlim(scale[0] * (lo[0] - pad[0]), scale[0] * (hi[0] + pad[0]))
    axes[0].set_ylim(scale[1] * (lo[1] - pad[1]), scale[1] * (hi[1] + pad[1]))


def _draw_wall(ax: Any, scenario: Any, style: FigureStyle, steps: int = 0) -> None:
    """Hatch the walls and draw the safety-distance curve, for any wall shape.

    Both come from the walls' exact point distance on a grid over the view, so
    polygons, segments and unions are drawn as faithfully as the half-plane. Moving
    walls (:class:`formulations.MovingWall`) are drawn where they stand at time 0;
    their outlines at the middle and the end of the run (``steps``) are dotted and
    labelled with the time.
    """
    sx, sy = style.position_scale
    (x_lo, x_hi), (y_lo, y_hi) = ax.get_xlim(), ax.get_ylim()
    gx, gy = np.meshgrid(np.linspace(x_lo, x_hi, 300) / sx, np.linspace(y_lo, y_hi, 300) / sy)
    grid = np.column_stack([gx.ravel(), gy.ravel()])

    def distances(time: int) -> np.ndarray:
        wall = wall_at(scenario.wall, time)
        return np.asarray(wall.distance_to(grid)).reshape(gx.shape)

    dist = distances(0)
    ax.contourf(sx * gx, sy * gy, dist, levels=[-1.0, 1e-12], colors=["0.85"],
                hatches=["///"], zorder=1)
    ax.contour(sx * gx, sy * gy, dist, levels=[scenario.safety_distance], colors="k",
               linestyles="--", linewidths=1.0, zorder=1)
    if is_moving(scenario.wall) and steps > 0:
        for time in sorted({steps // 2, steps}):
            ax.contour(sx * gx, sy * gy, distances(time), levels=[1e-12], colors="0.35",
                       linestyles=":", linewidths=1.0, zorder=1)
            for member in scenario.wall.members:
                if not is_moving(member):
                    continue
                vertices = getattr(wall_at(member, time), "vertices", None)
                if vertices is None:
                    continue
                corner = np.max(np.asarray(vertices, dtype=float), axis=0)
                if np.all(np.isfinite(corner)):
                    ax.annotate(f"k = {time}", (sx * corner[0], sy * corner[1]),
                                fontsize="x-small", color="0.3")
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(y_lo, y_hi)


def _draw_goal(ax: Any, scenario: Any, style: FigureStyle) -> None:
    """Mark a scenario's goal (and the circle within which it counts as reached)."""
    goal = getattr(scenario, "goal", None)
    if goal is None:
        return
    from matplotlib.patches import Ellipse

    sx, sy = style.position_scale
    g = np.asarray(goal, dtype=float).reshape(-1)
    r = float(getattr(scenario, "goal_radius", 0.0))
    ax.add_patch(Ellipse((sx * g[0], sy * g[1]), 2 * sx * r, 2 * sy * r, fill=False,
                         color="k", lw=1.0, zorder=5))
    ax.plot(sx * g[0], sy * g[1], marker="*", color="gold", mec="k", ms=12, ls="none",
            zorder=6)


def _distance_panel(ax: Any, logs: Mapping[str, ClosedLoopLog], scenario: Any,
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


def _bias_panel(ax: Any, logs: Mapping[str, ClosedLoopLog], colors: Mapping[str, str],
                style: FigureStyle) -> None:
    scale = style.bias_scale
    truth_log = max(logs.values(), key=lambda log: len(log.true_bias))
    true_bias = scale * np.asarray(truth_log.true_bias, dtype=float).reshape(
        len(truth_log.true_bias), -1)
    nd = true_bias.shape[1]

    def label(text: str, i: int) -> str:
        return text if nd == 1 else f"{text} [{i}]"

    k = np.arange(len(true_bias) + 1)
    for i in range(nd if true_bias.size else 0):
        ax.step(k, np.append(true_bias[:, i], true_bias[-1, i]), where="post", color="k",
                lw=1.6, label=label("true systematic error", i), zorder=5)
    point_styles = iter(["-", "-.", ":", (0, (5, 1))] * len(logs) * nd)
    for name, log in logs.items():
        if not log.bias_estimates:
            continue
        center = scale * np.array([c for c, _ in log.bias_estimates])
        half = scale * np.array([h for _, h in log.bias_estimates])
        k = np.arange(len(center))
        for i in range(center.shape[1]):
            lo, hi = center[:, i] - half[:, i], center[:, i] + half[:, i]
            if is_set_valued(log):
                ax.fill_between(k, lo, hi, color=colors[name], alpha=0.12, lw=0)
                ax.plot(k, hi, color=colors[name], ls="--", lw=1.2,
                        label=label(f"{name}: bias bound", i))
                ax.plot(k, lo, color=colors[name], ls="--", lw=1.2)
            else:
                ax.fill_between(k, lo, hi, color=colors[name], alpha=0.18, lw=0)
                ax.plot(k, center[:, i], color=colors[name], ls=next(point_styles), lw=1.3,
                        label=label(f"{name}: EKF d̂ ± 3σ", i))
    ax.set_ylabel(style.bias_label)
    ax.legend(loc="upper right", ncols=2, fontsize="small")
    ax.set_title("Systematic error: truth, EKF estimates (mean ± 3σ), the set method's bound",
                 loc="left", fontsize="medium")
