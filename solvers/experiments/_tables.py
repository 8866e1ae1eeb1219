"""Markdown tables of closed-loop results: one run per controller, or a campaign summary."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from setnmpc.errors import InvalidInputError

from .._markdown import markdown_table
from ._stats import curve_comparison, operating_points


def _cm(metres: object) -> str:
    return "–" if metres is None else f"{100 * float(metres):.2f}"  # type: ignore[arg-type]


def _pct(fraction: object) -> str:
    return "–" if fraction is None else f"{100 * float(fraction):.1f}%"  # type: ignore[arg-type]


def _ms(seconds: object) -> str:
    return "–" if seconds is None else f"{1000 * float(seconds):.1f}"  # type: ignore[arg-type]


def _check_rows(rows: object, argument: str, columns: tuple[str, ...]) -> None:
    """Refuse rows that are not ``{name: mapping}`` holding every column of a table."""
    if not isinstance(rows, Mapping) or not all(isinstance(m, Mapping) for m in rows.values()):
        raise InvalidInputError(f"{argument} must map each controller name to its metrics, got "
                                f"{type(rows).__name__}", argument=argument)
    for name, m in rows.items():
        missing = [c for c in columns if c not in m]
        if missing:
            raise InvalidInputError(f"{argument}: the metrics of {name!r} lack {missing}",
                                    argument=argument)


def runs_table(metrics: Mapping[str, Mapping[str, object]]) -> str:
    """One closed-loop run per controller: ``{controller: log.metrics()}`` as a table.

    Parameters
    ----------
    metrics : mapping of str to mapping
        Per controller name, the metrics of its run (:func:`run_metrics`).

    Returns
    -------
    str
        A GitHub markdown table, one row per controller.

    Raises
    ------
    InvalidInputError
        If ``metrics`` is not a mapping of controller names to metrics that hold the
        table's columns (``argument="metrics"``).
    """
    header = ("controller", "crash", "violation steps", "deep violation steps",
              "min distance [cm]", "mean distance [cm]", "containment", "ms per plan")
    _check_rows(metrics, "metrics", ("crash", "violation_steps", "deep_violation_steps",
                                     "min_distance", "mean_distance", "containment_rate",
                                     "mean_plan_seconds"))
    rows = [(name, "yes" if m["crash"] else "no", m["violation_steps"],
             m["deep_violation_steps"], _cm(m["min_distance"]), _cm(m["mean_distance"]),
             _pct(m["containment_rate"]), _ms(m["mean_plan_seconds"]))
            for name, m in metrics.items()]
    return markdown_table(header, rows)


def summary_table(summary: Mapping[str, object]) -> str:
    """A campaign's ``summary.json`` content as a table, one row per controller.

    Parameters
    ----------
    summary : mapping
        What :func:`summarize` returns (or ``summary.json`` read back).

    Returns
    -------
    str
        A GitHub markdown table.

    Raises
    ------
    InvalidInputError
        If ``summary`` is not a mapping with a ``"controllers"`` mapping of the
        table's columns per controller.
    """
    if not isinstance(summary, Mapping) or not isinstance(summary.get("controllers"), Mapping):
        raise InvalidInputError("summary must be a campaign summary (what summarize returns): a "
                                "mapping with a 'controllers' mapping", argument="summary")
    _check_rows(summary["controllers"], "summary",
                ("runs", "crashes", "runs_with_violation", "deep_violation_runs",
                 "violation_steps", "min_distance", "mean_distance", "containment_rate",
                 "mean_plan_seconds"))
    header = ("controller", "runs", "crashes", "runs with violation", "deep-violation runs",
              "violation steps", "min distance [cm]", "mean distance [cm]", "containment",
              "ms per plan")
    controllers: Mapping[str, Mapping[str, object]] = summary["controllers"]  # type: ignore[assignment]
    rows = [(name, m["runs"], m["crashes"], m["runs_with_violation"], m["deep_violation_runs"],
             m["violation_steps"], _cm(m["min_distance"]), _cm(m["mean_distance"]),
             _pct(m["containment_rate"]), _ms(m["mean_plan_seconds"]))
            for name, m in controllers.items()]
    return markdown_table(header, rows)


def _interval(stat: Mapping[str, object], scale: float, fmt: str) -> str:
    if stat.get("value") is None:
        return "–"
    value = f"{scale * float(stat['value']):{fmt}}"  # type: ignore[arg-type]
    if stat.get("low") is None or stat.get("high") is None:
        return value
    return (f"{value} [{scale * float(stat['low']):{fmt}}, "  # type: ignore[arg-type]
            f"{scale * float(stat['high']):{fmt}}]")  # type: ignore[arg-type]


def frontier_table(record: Mapping[str, object]) -> str:
    """A frontier's points (``frontier.json``) as a table: rates in % and distances in cm,
    each with its 95 % interval."""
    header = ("curve", "knob", "runs below s [%]", "deep-violation runs [%]", "crashes",
              "estimate lost (halted)", "mean distance [cm]", "mean of run minima [cm]")
    rows = []
    for p in record["points"]:  # type: ignore[attr-defined]
        knob, value = next(iter(p["knobs"].items()))
        rows.append((p["curve"], f"{knob}={value}", _interval(p["below_s"], 100, ".0f"),
                     _interval(p["deep_violation"], 100, ".0f"), p["crash"]["count"],
                     p["estimates_lost"], _interval(p["mean_distance"], 100, ".2f"),
                     _interval(p["mean_min_distance"], 100, ".2f")))
    return markdown_table(header, rows)


def operating_point_table(records: Mapping[str, Mapping[str, object]],
                          target: float = 0.05) -> str:
    """Per scenario and curve, the least conservative point with ≤ ``target`` of runs
    below ``s`` (:func:`~solvers.experiments._stats.operating_points`)."""
    header = ("scenario", "curve", "knob", "runs below s [%]", "deep-violation runs [%]",
              "crashes", "estimate lost (halted)", "mean distance [cm]",
              "mean of run minima [cm]")
    rows = []
    for scenario, record in records.items():
        for curve, p in operating_points(record, target).items():
            if p is None:
                rows.append((scenario, curve, f"none ≤ {100 * target:.0f} %", "–", "–", "–",
                             "–", "–", "–"))
                continue
            knob, value = next(iter(p["knobs"].items()))
            rows.append((scenario, curve, f"{knob}={value}", _interval(p["below_s"], 100, ".0f"),
                         _interval(p["deep_violation"], 100, ".0f"), p["crash"]["count"],
                         p["estimates_lost"], _interval(p["mean_distance"], 100, ".2f"),
                         _interval(p["mean_min_distance"], 100, ".2f")))
    return markdown_table(header, rows)


def curve_comparison_table(record: Mapping[str, object], curve: str, against: str) -> str:
    """Markdown table of :func:`~solvers.experiments._stats.curve_comparison`.

    Parameters
    ----------
    record : mapping
        The content of ``frontier.json``.
    curve, against : str
        The compared curve and the one interpolated to its mean distances.

    Returns
    -------
    str
        One row per compared point: its knob, mean distance, runs below ``s``, the
        other curve's runs below ``s`` at that distance, and the verdict.
    """
    header = (f"{curve}: knob", "mean distance [cm]", "runs below s [%]",
              f"{against} at that distance [%]", "verdict")
    rows = []
    for c in curve_comparison(record, curve, against):
        knob = ", ".join(f"{k}={v}" for k, v in c["knobs"].items() if k.endswith("kappa"))
        rows.append((knob, _interval(c["mean_distance"], 100, ".2f"),
                     _interval(c["below_s"], 100, ".1f"), _interval(c["against"], 100, ".1f"),
                     c["verdict"]))
    return markdown_table(header, rows)


def comparison_tables(record: Mapping[str, object], curves: Sequence[str],
                      baselines: Sequence[str]) -> str:
    """Each of ``curves`` against each of ``baselines`` at equal mean distance, as Markdown.

    :func:`curve_comparison_table` per pair present in ``record``; a pair with no point
    to compare gets a line saying so.
    """
    present = {p["curve"] for p in record["points"]}  # type: ignore[attr-defined]
    parts = []
    for curve in curves:
        for against in baselines:
            if curve not in present or against not in present:
                continue
            if curve_comparison(record, curve, against):
                parts.append(curve_comparison_table(record, curve, against))
            else:
                parts.append(f"*{curve} against {against}: no point to compare (none inside "
                             f"the other curve's distance range with at most 5 % of its runs "
                             f"halted).*")
    return "\n\n".join(parts)
