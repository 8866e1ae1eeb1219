"""Markdown tables of closed-loop results: one run per controller, or a campaign summary."""

from __future__ import annotations

from collections.abc import Mapping

from .._markdown import markdown_table


def _cm(metres: object) -> str:
    return "–" if metres is None else f"{100 * float(metres):.2f}"  # type: ignore[arg-type]


def _pct(fraction: object) -> str:
    return "–" if fraction is None else f"{100 * float(fraction):.1f}%"  # type: ignore[arg-type]


def _ms(seconds: object) -> str:
    return "–" if seconds is None else f"{1000 * float(seconds):.1f}"  # type: ignore[arg-type]


def runs_table(metrics: Mapping[str, Mapping[str, object]]) -> str:
    """One closed-loop run per controller: ``{controller: log.metrics()}`` as a table."""
    header = ("controller", "crash", "violation steps", "deep violation steps",
              "min distance [cm]", "mean distance [cm]", "containment", "ms per plan")
    rows = [(name, "yes" if m["crash"] else "no", m["violation_steps"],
             m["deep_violation_steps"], _cm(m["min_distance"]), _cm(m["mean_distance"]),
             _pct(m["containment_rate"]), _ms(m["mean_plan_seconds"]))
            for name, m in metrics.items()]
    return markdown_table(header, rows)


def summary_table(summary: Mapping[str, object]) -> str:
    """A campaign's ``summary.json`` content as a table, one row per controller."""
    header = ("controller", "runs", "crashes", "runs with violation", "deep-violation runs",
              "violation steps", "min distance [cm]", "mean distance [cm]", "containment",
              "ms per plan")
    controllers: Mapping[str, Mapping[str, object]] = summary["controllers"]  # type: ignore[assignment]
    rows = [(name, m["runs"], m["crashes"], m["runs_with_violation"], m["deep_violation_runs"],
             m["violation_steps"], _cm(m["min_distance"]), _cm(m["mean_distance"]),
             _pct(m["containment_rate"]), _ms(m["mean_plan_seconds"]))
            for name, m in controllers.items()]
    return markdown_table(header, rows)
