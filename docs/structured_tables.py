"""The tables of ``docs/structured.md``, rendered from the committed result files.

* ``campaign_rows(folders)``: one row per (campaign, controller) from ``summary.json``
  and ``runs.csv`` — runs below ``s`` with its Wilson 95 % interval, crashes, halts
  (estimate lost), mean distance with its BCa bootstrap 95 % interval over runs,
  containment of the truth in the controller's own ``3σ`` set;
* ``filter_rows()``: the filter-only study (``docs/results/structured-filter-only.json``);
* ``speed_rows()``: ``benchmarks/results/structured.json``.

Run: ``python docs/structured_tables.py`` prints every table, ``--write`` puts them
into ``docs/structured.md``; ``tests/test_structured_docs.py`` checks that the page
holds each row.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import sys
from pathlib import Path

from solvers.experiments._stats import bootstrap_mean_interval, wilson_interval

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"

#: The campaigns of the page per scenario: (label, folder), the preset's folder first
#: (learned constants since issue 30), then the older set-filter models on the same seeds.
PAIRS = {
    "landmark-bias": (("Constant offsets, learned", "campaign-landmark-bias"),
                      ("Constant offsets, carried", "campaign-landmark-bias-carried"),
                      ("per-update (before)", "campaign-landmark-bias-per-update")),
    "adversarial": (("Constant bias, learned, planned over", "campaign-adversarial"),
                    ("Constant bias, carried", "campaign-adversarial-carried"),
                    ("per-step (before)", "campaign-adversarial-per-step")),
    "drift": (("Drift bias", "campaign-drift"),
              ("per-step (before)", "campaign-drift-per-step")),
}

SET_CONTROLLER = "sets-of-densities"

CAMPAIGN_HEAD = ("| campaign | set filter's model | controller | runs | runs below s [%] | crashes "
                 "| halted | mean distance [cm] | truth in own 3σ set |\n"
                 "| :--- | :--- | :--- | ---: | ---: | ---: | ---: | ---: | ---: |")


def _runs(folder: str) -> dict[str, list[dict[str, str]]]:
    with (RESULTS / folder / "runs.csv").open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    out: dict[str, list[dict[str, str]]] = {}
    for row in rows:
        out.setdefault(row["controller"], []).append(row)
    return out


def controller_row(folder: str, label: str, controller: str) -> str:
    """One table row: the metrics of ``controller`` in campaign ``folder``."""
    summary = json.loads((RESULTS / folder / "summary.json").read_text(encoding="utf-8"))
    m = summary["controllers"][controller]
    runs = _runs(folder)[controller]
    below = sum(r["violation"] == "True" for r in runs)
    lo, hi = wilson_interval(below, len(runs))
    dist = [100 * float(r["mean_distance [m]"]) for r in runs]
    dlo, dhi = bootstrap_mean_interval(dist)
    return (f"| {folder} | {label} | {controller} | {m['runs']} "
            f"| {100 * below / len(runs):.1f} [{100 * lo:.1f}, {100 * hi:.1f}] | {m['crashes']} "
            f"| {m['estimates_lost']} | {100 * m['mean_distance']:.2f} [{dlo:.2f}, {dhi:.2f}] "
            f"| {100 * m['containment_rate']:.1f} % |")


def campaign_rows(scenario: str) -> list[str]:
    """The rows of one scenario's campaigns: the set controller of each (its filter's
    error model differs), then the baselines once (identical in all, same seeds and
    disturbances; their label is ``—``)."""
    (label, folder), *others = PAIRS[scenario]
    summary = json.loads((RESULTS / folder / "summary.json").read_text(encoding="utf-8"))
    rows = [controller_row(folder, label, SET_CONTROLLER)]
    rows += [controller_row(f, lab, SET_CONTROLLER) for lab, f in others]
    rows += [controller_row(folder, "—", c) for c in summary["controllers"]
             if c != SET_CONTROLLER]
    return rows


def filter_rows() -> list[str]:
    """The filter-only study's rows (one per filter)."""
    record = json.loads((RESULTS / "structured-filter-only.json").read_text(encoding="utf-8"))
    rows = ["| filter | runs | estimate lost | lost at step | heading half-width at 100 / 200 / "
            "300 [°, median] | truth in 3σ set (worst run) |",
            "| :--- | ---: | ---: | :--- | :--- | ---: |"]
    for name, f in record["filters"].items():
        s = f["summary"]
        steps = "–" if s["lost_steps"] is None else f"{s['lost_steps'][0]}–{s['lost_steps'][1]}"
        widths = " / ".join("lost" if s[f"heading_deg_{k}"] is None
                            else f"{s[f'heading_deg_{k}']['median']:.1f}"
                            for k in (100, 200, 300))
        rows.append(f"| {name} | {s['runs']} | {s['lost']} | {steps} | {widths} "
                    f"| {100 * s['min_containment']:.1f} % |")
    return rows


def speed_rows() -> list[str]:
    """The benchmark's rows (rendered by ``benchmarks/bench_structured.py``'s own table)."""
    spec = importlib.util.spec_from_file_location(
        "bench_structured", ROOT / "benchmarks" / "bench_structured.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(ROOT / "benchmarks"))   # its _machine import
    try:
        spec.loader.exec_module(bench)
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return str(bench.table(json.loads(bench.RESULTS.read_text(encoding="utf-8")))).splitlines()


PAGE = ROOT / "docs" / "structured.md"


def tables() -> dict[str, str]:
    """Every table of the page by its marker name (those whose files exist)."""
    out = {}
    for scenario, pair in PAIRS.items():
        if all((RESULTS / folder / "summary.json").exists() for _, folder in pair):
            out[f"campaign {scenario}"] = CAMPAIGN_HEAD + "\n" + "\n".join(campaign_rows(scenario))
    out["filter only"] = "\n".join(filter_rows())
    out["speed"] = "\n".join(speed_rows())
    return out


def write(page: Path = PAGE) -> None:
    """Replace each ``<!-- table NAME -->`` … ``<!-- end NAME -->`` block of the page."""
    text = page.read_text(encoding="utf-8")
    for name, table in tables().items():
        start, end = f"<!-- table {name} -->", f"<!-- end {name} -->"
        if start in text and end in text:
            head, rest = text.split(start, 1)
            text = head + start + "\n" + table + "\n" + end + rest.split(end, 1)[1]
    page.write_text(text, encoding="utf-8")


def main() -> None:
    if "--write" in sys.argv:
        write()
        print(f"wrote {PAGE}")
        return
    for name, table in tables().items():
        print(f"\n{name}\n{table}")


if __name__ == "__main__":
    main()
