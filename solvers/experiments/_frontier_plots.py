"""Figures of frontiers and campaigns: rates against mean distance; per-run minima."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from setnmpc.errors import InvalidInputError

from ._runs_csv import Row

_CM = 100.0
_CURVE_COLORS = ("tab:blue", "tab:cyan", "tab:orange", "tab:purple", "tab:brown", "tab:red",
                 "tab:olive", "tab:pink")
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def _curves(points: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    curves: dict[str, list[Mapping[str, Any]]] = {}
    for p in points:
        curves.setdefault(str(p["curve"]), []).append(p)
    return curves


def _err(stat: Mapping[str, Any], scale: float) -> tuple[float, list[list[float]]]:
    value = float(stat["value"]) * scale
    lo = value if stat["low"] is None else float(stat["low"]) * scale
    hi = value if stat["high"] is None else float(stat["high"]) * scale
    return value, [[max(value - lo, 0.0)], [max(hi - value, 0.0)]]


def _draw_curve(ax: Any, pts: Sequence[Mapping[str, Any]], rate: str, color: str,
                marker: str, label: str) -> None:
    """One curve on ``ax``: ``rate`` [% of runs] against the mean distance [cm], 95 %
    intervals as bars, each point labelled with the curve's first knob."""
    order = sorted(pts, key=lambda p: float(p["mean_distance"]["value"]))
    xs, ys = [], []
    for p in order:
        x, xerr = _err(p["mean_distance"], _CM)
        y, yerr = _err(p[rate], 100.0)
        ax.errorbar(x, y, xerr=xerr, yerr=yerr, color=color, marker=marker,
                    markersize=4, capsize=2, linewidth=0.8)
        xs.append(x)
        ys.append(y)
    ax.plot(xs, ys, color=color, linewidth=1.2, label=label)
    knob = next(iter(order[0]["knobs"]))
    for p, x, y in zip(order, xs, ys, strict=True):
        ax.annotate(f"{p['knobs'][knob]:g}" if isinstance(p["knobs"][knob], float)
                    else str(p["knobs"][knob]), (x, y), textcoords="offset points",
                    xytext=(3, 3), fontsize=6, color=color)


def plot_frontier(record: Mapping[str, Any], path: str | Path) -> Path:
    """``frontier.png``: runs below ``s`` and runs with a deep violation (percent of runs)
    against the mean distance [cm], one curve per family, 95 % intervals as bars."""
    from matplotlib.figure import Figure  # no pyplot: no global backend state

    fig = Figure(figsize=(11.0, 4.4), layout="constrained")
    axes = fig.subplots(1, 2, sharex=True)
    for i, (curve, pts) in enumerate(_curves(record["points"]).items()):
        color, marker = _CURVE_COLORS[i % len(_CURVE_COLORS)], _MARKERS[i % len(_MARKERS)]
        for ax, rate in zip(axes, ("below_s", "deep_violation"), strict=True):
            _draw_curve(ax, pts, rate, color, marker, curve)
    s = float(record["safety_distance"]) * _CM
    for ax, title in zip(axes, ("runs below the safety distance s",
                                "runs with a deep violation (d < s − 3σ)"), strict=True):
        ax.axvline(s, color="0.6", linestyle=":", linewidth=1)
        ax.set_xlabel("mean distance to the wall [cm] (smaller: less conservative)")
        ax.set_ylabel("% of runs")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{record['scenario']}: {record['runs']} runs per point, seeds "
                 f"{record['seed']}–{record['seed'] + record['runs'] - 1}; points labelled "
                 "with the curve's knob (κ)", fontsize=10)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    return out


def plot_frontier_panels(records: Mapping[str, Mapping[str, Any]], path: str | Path,
                         target: float = 0.05, title: str = "") -> Path:
    """:func:`frontier_panels` saved as a PNG at ``path``."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    frontier_panels(records, target, title).savefig(out, dpi=110)
    return out


def frontier_panels(records: Mapping[str, Mapping[str, Any]], target: float = 0.05,
                    title: str = "") -> Any:
    """One panel per frontier: runs below ``s`` [% of runs] against the mean distance
    [cm], one curve per family (the same colour for a curve in every panel), 95 %
    intervals as bars, the ``target`` rate as a dashed line; three panels a row, the
    legend in a spare cell.

    Parameters
    ----------
    records : mapping
        Panel title -> the content of a ``frontier.json``.
    target : float
        The operating level drawn in every panel (a fraction of runs).
    title : str
        The figure's title (default: the first frontier's seeds).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    if not records:
        raise InvalidInputError("records: no frontier to draw", argument="records")

    labels: list[str] = []
    for rec in records.values():
        labels += [c for c in _curves(rec["points"]) if c not in labels]
    ncols = min(3, len(records))
    nrows = -(-len(records) // ncols)
    fig = Figure(figsize=(4.2 * ncols, 3.6 * nrows), layout="constrained")
    grid = np.atleast_1d(fig.subplots(nrows, ncols)).ravel()
    axes, spare = grid[:len(records)], grid[len(records):]
    for ax in spare:
        ax.axis("off")
    for ax, (name, rec) in zip(axes, records.items(), strict=True):
        for curve, pts in _curves(rec["points"]).items():
            i = labels.index(curve)
            _draw_curve(ax, pts, "below_s", _CURVE_COLORS[i % len(_CURVE_COLORS)],
                        _MARKERS[i % len(_MARKERS)], curve)
        ax.axhline(100 * target, color="0.5", linestyle="--", linewidth=1)
        ax.set_ylim(-1, 30)
        ax.set_xlabel("mean distance to the wall [cm]")
        ax.set_title(f"{name} ({rec['runs']} runs per point)", fontsize=10)
        ax.grid(alpha=0.3)
    for ax in axes[::ncols]:
        ax.set_ylabel("% of runs below s")
    handles = {h.get_label(): h for ax in axes for h in ax.get_lines()
               if not h.get_label().startswith("_")}
    where = spare[-1] if len(spare) else axes[-1]
    where.legend(list(handles.values()), list(handles), loc="center" if len(spare) else
                 "upper right", fontsize=8, title="dashed: the 5 % operating level",
                 title_fontsize=8)
    first = next(iter(records.values()))
    fig.suptitle(title or f"Frontiers on seeds {first['seed']}–"
                 f"{first['seed'] + first['runs'] - 1}; points labelled with the curve's "
                 "knob (κ)", fontsize=11)
    return fig


def plot_min_distances(rows: Sequence[Row], safety_distance: float, path: str | Path,
                       title: str = "") -> Path:
    """``min_distance.png``: the empirical distribution of the per-run minimum distance,
    one curve per controller, with the safety distance and the wall marked."""
    from matplotlib.figure import Figure

    by: dict[str, list[float]] = {}
    for r in rows:
        if r["min_distance"] is not None and np.isfinite(float(r["min_distance"])):  # type: ignore[arg-type]
            by.setdefault(str(r["controller"]), []).append(float(r["min_distance"]))  # type: ignore[arg-type]
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.subplots()
    for i, (name, vals) in enumerate(by.items()):
        v = np.sort(np.asarray(vals)) * _CM
        ax.step(v, np.arange(1, v.size + 1) / v.size, where="post",
                color=_CURVE_COLORS[i % len(_CURVE_COLORS)], label=f"{name} ({v.size} runs)")
    ax.axvline(safety_distance * _CM, color="0.4", linestyle="--", linewidth=1,
               label="safety distance s")
    ax.axvline(0.0, color="k", linewidth=1.5, label="wall")
    ax.set_xlabel("minimum distance to the wall in a run [cm]")
    ax.set_ylabel("fraction of runs with a smaller minimum")
    ax.set_title(title or "per-run minimum distance", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    return out
