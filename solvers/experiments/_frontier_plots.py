"""Figures of frontiers and campaigns: rates against mean distance; per-run minima."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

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


def plot_frontier(record: Mapping[str, Any], path: str | Path) -> Path:
    """``frontier.png``: runs below ``s`` and runs with a deep violation (percent of runs)
    against the mean distance [cm], one curve per family, 95 % intervals as bars."""
    from matplotlib.figure import Figure  # no pyplot: no global backend state

    fig = Figure(figsize=(11.0, 4.4), layout="constrained")
    axes = fig.subplots(1, 2, sharex=True)
    for i, (curve, pts) in enumerate(_curves(record["points"]).items()):
        color, marker = _CURVE_COLORS[i % len(_CURVE_COLORS)], _MARKERS[i % len(_MARKERS)]
        order = sorted(pts, key=lambda p: float(p["mean_distance"]["value"]))
        for ax, rate in zip(axes, ("below_s", "deep_violation"), strict=True):
            xs, ys = [], []
            for p in order:
                x, xerr = _err(p["mean_distance"], _CM)
                y, yerr = _err(p[rate], 100.0)
                ax.errorbar(x, y, xerr=xerr, yerr=yerr, color=color, marker=marker,
                            markersize=4, capsize=2, linewidth=0.8)
                xs.append(x)
                ys.append(y)
            ax.plot(xs, ys, color=color, linewidth=1.2, label=curve)
            first = order[0]["knobs"]
            knob = next(iter(first))
            for p, x, y in zip(order, xs, ys, strict=True):
                ax.annotate(f"{p['knobs'][knob]:g}" if isinstance(p["knobs"][knob], float)
                            else str(p["knobs"][knob]), (x, y), textcoords="offset points",
                            xytext=(3, 3), fontsize=6, color=color)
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
