"""Rewrite the frontier tables of ``docs/frontiers.md`` and ``docs/verdicts.md`` from the files.

Run from the repository root after a frontier campaign::

    python docs/update_frontier_tables.py

Every table row comes from ``docs/results/frontier-SCENARIO/frontier.json`` through
:func:`solvers.experiments._tables.frontier_table` and ``operating_point_table``
(``tests/test_frontier_docs.py`` checks that the pages hold them); the prose around
the tables is written by hand and has to be read against the new numbers.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from solvers.experiments._tables import (
    comparison_tables,
    frontier_table,
    operating_point_table,
)

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("paper", "landmark-bias", "switching", "adversarial")
#: Further sections of docs/frontiers.md: frontier folder -> the frontier whose set
#: curves its baseline curves are compared with (the same seeds and disturbances).
EXTRA_SECTIONS = {"long": "long", "switching-walk003": "switching",
                  "switching-walk01": "switching", "switching-walk10": "switching",
                  "adversarial-walk003": "adversarial", "adversarial-walk032": "adversarial",
                  "paper-walk003": "paper", "switching-heldout": "switching-heldout",
                  "long-walk003": "long", "long-walk032": "long"}
#: The set curves compared with each baseline curve at equal mean distance.
SET_CURVES = ("sets-of-densities (filter_gain=combined)", "sets-of-densities (filter_gain=kalman)")
BASELINES = ("ekf-margin", "multi-stage")


def comparisons(record: dict) -> str:
    """The curve-against-curve tables of one scenario, as Markdown."""
    return comparison_tables(record, SET_CURVES, BASELINES)


def _record(name: str) -> dict:
    path = ROOT / "docs" / "results" / f"frontier-{name}" / "frontier.json"
    return json.loads(path.read_text(encoding="utf-8"))


def _replace_table(lines: list[str], start: int, table: str) -> list[str]:
    """Replace the Markdown table that begins at or after line ``start``."""
    i = start
    while not lines[i].startswith("|"):
        i += 1
    j = i
    while j < len(lines) and lines[j].startswith("|"):
        j += 1
    return lines[:i] + table.splitlines() + lines[j:]


def merged(sets: dict, baselines: dict) -> dict:
    """The set curves of one frontier with the baseline curves of another (same seeds)."""
    keep = [p for p in sets["points"] if p["curve"] in SET_CURVES]
    return {**baselines, "points": keep + list(baselines["points"])}


def update_page(path: Path) -> None:
    """The per-scenario tables and commands of ``docs/frontiers.md``."""
    lines = path.read_text(encoding="utf-8").splitlines()
    sections = {**{name: name for name in SCENARIOS}, **EXTRA_SECTIONS}
    for name, sets_from in sections.items():
        if not (ROOT / "docs" / "results" / f"frontier-{name}").exists():
            continue
        record = _record(name)
        compared = record if sets_from == name else merged(_record(sets_from), record)
        head = lines.index(f"## `{name}`")
        lines = _replace_table(lines, head, frontier_table(record))
        for k in range(head, len(lines)):
            scenario = f"docs/scenarios/{name}-round2-defaults.toml"  # as it was made
            command = f"`setnmpc frontier --scenario {scenario} "
            if name in SCENARIOS and lines[k].startswith(command):
                lines[k] = (f"`setnmpc frontier --scenario {scenario} --runs {record['runs']} "
                            f"--seed {record['seed']} --out docs/results/frontier-{name} "
                            "--workers 2`")
                break
        start = lines.index(f"<!-- comparisons {name} -->")
        end = lines.index(f"<!-- end comparisons {name} -->")
        lines = [*lines[:start + 1], "", *comparisons(compared).splitlines(), "",
                 *lines[end:]]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def update_verdicts(path: Path) -> None:
    """The operating-point table of the verdicts page (headed ``| scenario ... | curve``)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    head = next(i for i, line in enumerate(lines)
                if re.match(r"\| scenario +\| +curve", line))
    table = operating_point_table({name: _record(name) for name in SCENARIOS})
    lines = _replace_table(lines, head, table)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    update_page(ROOT / "docs" / "frontiers.md")
    update_verdicts(ROOT / "docs" / "verdicts.md")
