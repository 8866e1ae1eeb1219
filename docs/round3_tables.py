"""The tables of ``docs/round3.md``, rendered from the round-three frontier folders.

Each folder ``docs/results/round3-*`` is one frontier (``frontier.json`` and a runs file
per point); its table lists every point: runs, runs below ``s`` with the Wilson 95 %
interval ``(p + z²/2n ± z √(p(1−p)/n + z²/4n²)) / (1 + z²/n)``, ``z = 1.96``, and the
mean over runs of the run's mean distance. ``python docs/round3_tables.py --write``
puts each table between ``<!-- table FOLDER -->`` and ``<!-- end FOLDER -->`` in the
page; ``tests/test_round3_docs.py`` re-derives every row from the runs files itself.
"""

from __future__ import annotations

import csv
import json
import math
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGE = ROOT / "docs" / "round3.md"
HEAD = ("| controller | knob | runs | runs below s | Wilson 95 % interval | mean distance [cm] |\n"
        "|---|---|---:|---:|---:|---:|")


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of ``k`` successes in ``n``."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def table(folder: str) -> str:
    """The markdown table of one frontier folder."""
    root = RESULTS / folder
    lines = [HEAD]
    for point in json.loads((root / "frontier.json").read_text(encoding="utf-8"))["points"]:
        with (root / point["folder"] / "runs.csv").open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        below = sum(int(r["violation_steps"]) > 0 for r in rows)
        lo, hi = wilson(below, len(rows))
        knob = ", ".join(f"{k} {v}" for k, v in point["knobs"].items())
        mean = sum(float(r["mean_distance [m]"]) for r in rows) / len(rows)
        lines.append(f"| {point['controller']} | {knob} | {len(rows)} | {below} "
                     f"({100 * below / len(rows):.1f} %) | {100 * lo:.1f}–{100 * hi:.1f} % | "
                     f"{100 * mean:.2f} |")
    return "\n".join(lines)


#: The one configuration of each family (round two's rule, docs/blind.md): folder
#: suffix and knobs of the point.
ONE = {"sets-of-densities": ("set-one", {"set_kappa": 3.0, "filter_gain": "kalman"}),
       "ekf-margin": ("baselines", {"margin_kappa": 3.5}),
       "multi-stage": ("baselines", {"multistage_kappa": 3.5})}


def _point_rows(folder: str, controller: str, knobs: dict) -> list[dict[str, str]] | None:
    """The runs of one point of a frontier folder (``None`` when it is not there)."""
    root = RESULTS / folder
    if not (root / "frontier.json").exists():
        return None
    for point in json.loads((root / "frontier.json").read_text(encoding="utf-8"))["points"]:
        if point["controller"] == controller and point["knobs"] == knobs:
            with (root / point["folder"] / "runs.csv").open(newline="", encoding="utf-8") as fh:
                return list(csv.DictReader(fh))
    return None


def one_configuration_table() -> str:
    """Rows = scenarios with the set family's point run, columns = families at their one
    configuration: "runs below s [Wilson interval] at mean distance"."""
    lines = ["| scenario | " + " | ".join(ONE) + " |", "|---|" + "---:|" * len(ONE)]
    for scenario in ("paper", "switching", "adversarial", "drift", "landmark-bias", "lane"):
        cells = []
        for controller, (suffix, knobs) in ONE.items():
            rows = _point_rows(f"round3-{scenario}-{suffix}", controller, knobs)
            if rows is None:
                cells.append("—")
                continue
            below = sum(int(r["violation_steps"]) > 0 for r in rows)
            lo, hi = wilson(below, len(rows))
            mean = sum(float(r["mean_distance [m]"]) for r in rows) / len(rows)
            cells.append(f"{below}/{len(rows)} [{100 * lo:.1f}–{100 * hi:.1f} %] at "
                         f"{100 * mean:.2f} cm")
        if cells[0] != "—":
            lines.append(f"| {scenario} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write() -> None:
    """Replace every marked table of the page by the one its folder gives."""
    text = PAGE.read_text(encoding="utf-8")

    def fill(match: re.Match[str]) -> str:
        folder = match.group(1)
        body = one_configuration_table() if folder == "one-configuration" else table(folder)
        return f"<!-- table {folder} -->\n{body}\n<!-- end {folder} -->"

    PAGE.write_text(re.sub(r"<!-- table (\S+) -->\n.*?<!-- end \1 -->", fill, text,
                           flags=re.S), encoding="utf-8")


if __name__ == "__main__":
    if "--write" in sys.argv[1:]:
        write()
    else:
        for name in sorted(p.name for p in RESULTS.glob("round3-*")):
            print(f"## {name}\n\n{table(name)}\n")
