"""Safety-versus-conservatism frontiers: every controller family along its knobs.

:func:`run_frontier` runs one campaign per :class:`~solvers.experiments._sweep.SweepPoint`
(``DIR/<controller>/<knob=value,...>/``, each resumable like any campaign) on one
executor, all on the same seeds, then writes

* ``DIR/frontier.json`` — per point its knobs and, with 95 % confidence intervals
  (Wilson for rates, BCa bootstrap for means): the fraction of runs below the
  safety distance, of runs with a deep violation, of crashes, and the means over
  runs of the mean and of the minimum distance;
* ``DIR/frontier.png`` — fraction of runs below ``s`` (and with a deep violation)
  against the mean distance, one curve per family, the intervals as error bars.

A point *dominates* another when it has fewer runs below ``s`` with an interval
entirely below the other's, at an equal or smaller mean distance.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from setnmpc.errors import InvalidInputError

from ._campaign import campaign_executor, run_campaign
from ._controllers import make_controller
from ._files import write_atomic
from ._presets import CampaignScenario, load_scenario
from ._runs_csv import Row, estimate_was_lost, read_runs
from ._stats import TARGET_BELOW_S as TARGET_BELOW_S
from ._stats import bootstrap_mean_interval, wilson_interval
from ._stats import curve_comparison as curve_comparison
from ._stats import operating_points as operating_points
from ._sweep import DEFAULT_SWEEP, SweepPoint, sweep_points

#: Rates of a frontier point: name and the runs.csv flag it counts.
RATES = {"below_s": "violation", "deep_violation": "deep_violation", "crash": "crash"}
#: Means of a frontier point: name and the per-run metric it averages.
MEANS = {"mean_distance": "mean_distance", "mean_min_distance": "min_distance"}


def point_statistics(rows: Sequence[Row]) -> dict[str, object]:
    """Rates and means of one point's runs, each with its 95 % interval.

    ``{name: {"value", "low", "high"}}`` for :data:`RATES` (fractions of runs) and
    :data:`MEANS` (metres), plus ``runs`` and ``estimates_lost``.
    """
    n = len(rows)
    if n == 0:
        raise InvalidInputError("a frontier point has no runs")
    out: dict[str, object] = {"runs": n}
    for name, flag in RATES.items():
        k = sum(bool(r[flag]) for r in rows)
        lo, hi = wilson_interval(k, n)
        out[name] = {"value": k / n, "low": lo, "high": hi, "count": k}
    for name, metric in MEANS.items():
        vals = np.array([r[metric] for r in rows if r[metric] is not None], dtype=float)
        vals = vals[np.isfinite(vals)]
        lo, hi = (bootstrap_mean_interval(vals) if vals.size >= 2
                  else (float("nan"), float("nan")))
        out[name] = {"value": float(vals.mean()) if vals.size else None,
                     "low": lo if np.isfinite(lo) else None,
                     "high": hi if np.isfinite(hi) else None}
    out["estimates_lost"] = sum(estimate_was_lost(r) for r in rows)
    return out


def run_frontier(scenario: CampaignScenario | str | Path, runs: int, seed: int = 0,
                 out_dir: str | Path = "out/frontier",
                 sweep: Mapping[str, object] | None = None, *,
                 workers: int | None = None, scheduler: str | None = None,
                 progress: bool = True, stream: TextIO | None = None) -> dict[str, Any]:
    """Run (or resume) the campaigns of a sweep and write ``frontier.json`` and the figure.

    Parameters
    ----------
    scenario : CampaignScenario, str or Path
        The scenario (a registered name, a TOML file, ``module:function``).
    runs, seed
        Runs per point, first seed (run ``i`` uses ``seed + i`` at every point).
    out_dir : str or Path
        The frontier's folder; each point's campaign is a sub-folder.
    sweep : mapping, optional
        ``{controller: {knob: [values]}}``, or a list of such grids per controller
        (default :data:`DEFAULT_SWEEP`; :func:`~solvers.experiments._sweep.sweep_points`).
    workers, scheduler
        The local pool's size, or a Dask scheduler address (one executor serves all
        points).
    progress, stream
        A progress line per point.

    Returns
    -------
    dict
        The content of ``frontier.json``.

    Raises
    ------
    ValueError
        For a bad sweep (naming the family and knob) before anything runs, or as
        :func:`run_campaign`.
    CampaignError
        For a frontier on the local pool started from the top level of a script,
        outside ``if __name__ == "__main__":`` (the pool's workers import the script
        again; :func:`run_campaign` has the details), before anything runs.
    """
    sc = scenario if isinstance(scenario, CampaignScenario) else load_scenario(scenario)
    points = sweep_points(DEFAULT_SWEEP if sweep is None else sweep, sc.settings)
    _check_points_fit(sc, points)
    out = Path(out_dir)
    results = []
    with campaign_executor(workers, scheduler) as ex:
        for point in points:
            sub = replace(sc, settings=point.settings(sc.settings))
            res = run_campaign(sub, runs, seed, out / point.slug, controllers=[point.controller],
                               executor=ex, progress=progress, stream=stream)
            results.append((point, res.out_dir))
    record = frontier_record(sc.name, runs, seed, results, safety_distance(sc))
    write_atomic(out / "frontier.json", json.dumps(record, indent=2, allow_nan=False) + "\n")
    from ._frontier_plots import plot_frontier

    plot_frontier(record, out / "frontier.png")
    return record


def _check_points_fit(sc: CampaignScenario, points: Sequence[SweepPoint]) -> None:
    """Build every point's controller on the scenario once, before anything runs.

    Raises
    ------
    ValueError
        Naming the family, for a controller the scenario cannot carry (e.g.
        ``ekf-offsets`` on a scenario without landmark survey error).
    """
    built = sc.check()
    for point in points:
        try:
            make_controller(point.controller, built, point.settings(sc.settings))
        except (ValueError, TypeError) as exc:
            raise InvalidInputError(f"sweep family {point.controller!r} does not fit scenario "
                                    f"{sc.name!r}: {exc}", argument='sweep') from None


def safety_distance(sc: CampaignScenario) -> float:
    """``s`` of the built scenario."""
    return float(sc.build().safety_distance)


def frontier_record(scenario: str, runs: int, seed: int,
                    results: Sequence[tuple[SweepPoint, Path]], s: float) -> dict[str, Any]:
    """``frontier.json``'s content from the points' campaign folders (``runs.csv`` only)."""
    seeds = range(seed, seed + runs)
    points = []
    for point, folder in results:
        first: dict[object, Row] = {}
        for r in read_runs(Path(folder) / "runs.csv"):
            if r["seed"] in seeds and r["controller"] == point.controller:
                first.setdefault(r["seed"], r)  # a repeated row counts once, as in summaries
        rows = [first[k] for k in sorted(first)]  # type: ignore[type-var]
        points.append({"controller": point.controller, "curve": point.curve,
                       "knobs": dict(point.knobs), "folder": point.slug,
                       **point_statistics(rows)})
    return {"scenario": scenario, "runs": runs, "seed": seed, "safety_distance": s,
            "points": points}
