"""One configuration per controller family, chosen by one stated rule over several frontiers.

A user who does not know which error process their robot has picks one
configuration and lives with it. :func:`select_configurations` applies the rule a
user can state before seeing the test seeds: per family, among the points run on
*every* given frontier (the same knobs), keep those whose worst frontier has at most
``target`` of its runs flagged by ``metric`` (and at most ``target`` of them halted),
and choose the least conservative one — the smallest worst-frontier ``cost``:

    choice = argmin_{points q}  max_f cost_f(q)   s.t.  max_f metric_f(q) ≤ target,
                                                        max_f halted_f(q) ≤ target.

``setnmpc select FOLDER ...`` prints the choice for committed frontier folders.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from setnmpc.errors import InvalidInputError

from .._markdown import markdown_table
from ._frontier import MEANS, RATES


@dataclass(frozen=True)
class Selection:
    """The configuration a family's rule chose, and what it gives on each frontier."""

    controller: str
    """The registered controller (the family)."""
    knobs: dict[str, object]
    """The chosen point's knobs."""
    worst_frontier: str
    """The frontier with the highest ``metric`` at the chosen point."""
    worst_metric: float
    """That highest ``metric`` (a fraction of runs)."""
    worst_cost: float
    """The largest ``cost`` over the frontiers at the chosen point (what was minimised)."""
    per_frontier: dict[str, dict[str, float]]
    """Per frontier: ``metric``, ``cost`` and the halted fraction at the chosen point."""


def check_rule(metric: object, cost: object, target: object) -> tuple[str, str, float]:
    """The rule's arguments checked: known metric and cost, a target in ``[0, 1]``.

    Raises
    ------
    ValueError
        Naming the argument: an unknown ``metric`` (not one of the frontier rates) or
        ``cost`` (not one of its means), or a ``target`` outside ``[0, 1]``.
    """
    if metric not in RATES:
        raise InvalidInputError(f"unknown metric {metric!r}; a rule's metric is one of "
                                f"{', '.join(RATES)}", argument='metric')
    if cost not in MEANS:
        raise InvalidInputError(f"unknown cost {cost!r}; a rule's cost is one of "
                                f"{', '.join(MEANS)}", argument='cost')
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not 0 <= target <= 1:
        raise InvalidInputError(f"target must be a fraction in [0, 1], got {target!r}",
                                argument='target')
    return str(metric), str(cost), float(target)


def select_configurations(frontiers: Mapping[str, Mapping[str, Any]], *,
                          metric: str = "below_s", target: float = 0.05,
                          cost: str = "mean_distance") -> dict[str, Selection | None]:
    """Per family, the least conservative point whose worst frontier meets the target.

    Parameters
    ----------
    frontiers : mapping
        Label (e.g. the scenario) to the content of a ``frontier.json``.
    metric : str
        The rate held at or below ``target`` on every frontier: ``"below_s"``,
        ``"deep_violation"`` or ``"crash"``.
    target : float
        The largest admitted fraction of runs (also of halted runs).
    cost : str
        The conservatism minimised over the worst frontier: ``"mean_distance"`` or
        ``"mean_min_distance"``.

    Returns
    -------
    dict
        Controller to its :class:`Selection`, or ``None`` when no point of the family
        meets the target on every frontier (families missing from a frontier are left
        out).

    Raises
    ------
    ValueError
        For an unknown ``metric`` or ``cost``, a ``target`` outside ``[0, 1]`` or no
        frontiers.
    """
    metric, cost, target = check_rule(metric, cost, target)
    if not frontiers:
        raise InvalidInputError("select_configurations needs at least one frontier",
                                argument='frontiers')
    table: dict[tuple[str, str], dict[str, Mapping[str, Any]]] = {}
    for label, record in frontiers.items():
        for p in record["points"]:
            key = (str(p["controller"]), json.dumps(p["knobs"], sort_keys=True))
            table.setdefault(key, {})[label] = p
    families = {c for c, _ in table}
    out: dict[str, Selection | None] = {}
    for family in sorted(families):
        best: Selection | None = None
        for (controller, _), per in table.items():
            if controller != family or set(per) != set(frontiers):
                continue
            values = {f: {"metric": float(p[metric]["value"]),
                          "cost": float(p[cost]["value"]),
                          "halted": p["estimates_lost"] / p["runs"]} for f, p in per.items()}
            if any(v["metric"] > target or v["halted"] > target for v in values.values()):
                continue
            worst = max(values, key=lambda f: values[f]["metric"])
            worst_cost = max(v["cost"] for v in values.values())
            if best is None or worst_cost < best.worst_cost:
                first = next(iter(per.values()))
                best = Selection(family, dict(first["knobs"]), worst, values[worst]["metric"],
                                 worst_cost, values)
        if any(c == family and set(per) == set(frontiers) for (c, _), per in table.items()):
            out[family] = best
    return out


def load_frontiers(folders: list[str | Path]) -> dict[str, dict[str, Any]]:
    """``frontier.json`` of each folder, by folder name.

    Raises
    ------
    ValueError
        For a folder without a readable ``frontier.json`` or two folders of one name.
    """
    out: dict[str, dict[str, Any]] = {}
    for folder in folders:
        path = Path(folder) / "frontier.json"
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InvalidInputError(f"{path}: cannot read the frontier: {exc}",
                                    argument='folders') from None
        name = Path(folder).resolve().name
        if name in out:
            raise InvalidInputError(f"two frontier folders are named {name!r}",
                                    argument='folders')
        out[name] = record
    return out


def selection_table(chosen: Mapping[str, Selection | None], metric: str, cost: str) -> str:
    """The choices as a Markdown table (fractions in %, distances in cm)."""
    rows = []
    for family, sel in chosen.items():
        if sel is None:
            rows.append((family, "none meets the target", "–", "–", "–"))
            continue
        knobs = ", ".join(f"{k}={v}" for k, v in sel.knobs.items())
        rows.append((family, knobs, sel.worst_frontier, f"{100 * sel.worst_metric:.1f}",
                     f"{100 * sel.worst_cost:.2f}"))
    return markdown_table(("family", "point chosen", "worst frontier", f"{metric} there [%]",
                           f"worst {cost} [cm]"), rows)
