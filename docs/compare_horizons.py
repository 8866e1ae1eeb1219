"""The blocked 10-step campaigns against the committed 3-step ones, seed for seed.

Run from the repository root::

    python docs/compare_horizons.py [--write]

For ``paper`` and ``long``, reads ``docs/results/campaign-NAME-blocked10/runs.csv``
(which may be partial: a campaign still running or stopped, resumable with its
command) and the committed ``docs/results/campaign-NAME/runs.csv``, takes the
seeds ``0 … k − 1`` that the blocked campaign has finished for every controller,
and summarizes both on exactly those seeds with :func:`solvers.experiments.summarize`.
``--write`` stores the result in ``docs/results/horizon-comparison.json`` and
fills ``docs/horizons.md``: this table (between ``<!-- horizon-table:start/end -->``)
and, from ``benchmarks/results/planner_hard.json``, the hard-state table and the
sentence on the issue's targets (``bench_hard_states.table`` / ``targets_sentence``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
OUT = RESULTS / "horizon-comparison.json"
PAGE = ROOT / "docs" / "horizons.md"
CAMPAIGNS = {"paper": 100, "long": 50}  # the blocked campaigns' --runs
CONTROLLERS = ("sets-of-densities", "ekf", "ekf-margin")
#: The summary entries compared.
KEYS = ("runs", "crashes", "estimates_lost", "runs_with_violation", "deep_violation_runs",
        "min_distance", "mean_distance", "mean_min_distance", "crash_seeds")


def finished_seeds(rows: list[dict]) -> int:
    """``k``: seeds ``0 … k − 1`` each have a row of every controller."""
    have = {(int(r["seed"]), r["controller"]) for r in rows}
    k = 0
    while all((k, c) in have for c in CONTROLLERS):
        k += 1
    return k


def compare() -> dict:
    """Per campaign: the finished seeds and both summaries on them."""
    from solvers.experiments import read_runs, summarize

    out = {}
    for name, planned in CAMPAIGNS.items():
        blocked = read_runs(RESULTS / f"campaign-{name}-blocked10" / "runs.csv")
        base = read_runs(RESULTS / f"campaign-{name}" / "runs.csv")
        k = finished_seeds(blocked)
        entry = {"planned_runs": planned, "finished_seeds": k,
                 "command": f"setnmpc compare --scenario docs/scenarios/{name}-blocked10.toml "
                            f"--runs {planned} --out docs/results/campaign-{name}-blocked10 "
                            "--workers 1"}
        for label, rows, scen in (("blocked10", blocked, f"{name}-blocked10"),
                                  ("horizon3", base, name)):
            summary = summarize(rows, scen, k, 0, list(CONTROLLERS))["controllers"]
            entry[label] = {c: {key: summary[c][key] for key in KEYS}  # type: ignore[index]
                            for c in CONTROLLERS}
        out[name] = entry
    return out


def table(results: dict) -> str:
    """Markdown: per campaign and controller, 3-step against blocked 10-step."""
    lines = ["| campaign (seeds) | controller | horizon | runs | crashes | estimate lost "
             "(halted) | runs below s | deep-violation runs | min distance [cm] | "
             "mean distance [cm] | mean of run minima [cm] |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, entry in results.items():
        seeds = f"{name} (0–{entry['finished_seeds'] - 1})"
        for c in CONTROLLERS:
            for label, text in (("horizon3", "N = 3"), ("blocked10", "N = 10 (1, 1, 2, 2, 4)")):
                s = entry[label][c]
                lines.append(f"| {seeds} | {c} | {text} | {s['runs']} | {s['crashes']} | "
                             f"{s['estimates_lost']} | {s['runs_with_violation']} | "
                             f"{s['deep_violation_runs']} | {100 * s['min_distance']:.2f} | "
                             f"{100 * s['mean_distance']:.2f} | "
                             f"{100 * s['mean_min_distance']:.2f} |")
    return "\n".join(lines)


def findings(results: dict) -> str:
    """The comparison in words, per campaign: 3-step → blocked 10-step."""
    def pair(entry: dict, controller: str, key: str, scale: float | None = None) -> str:
        a, b = (entry[h][controller][key] for h in ("horizon3", "blocked10"))
        return f"{a} → {b}" if scale is None else f"{scale * a:.2f} → {scale * b:.2f}"

    parts = []
    for name, e in results.items():
        k = e["finished_seeds"]
        parts.append(
            f"on `{name}` seeds 0–{k - 1} ({k} of the {e['planned_runs']} planned), "
            f"3-step → blocked 10-step: sets-of-densities runs below s "
            f"{pair(e, 'sets-of-densities', 'runs_with_violation')}, crashes "
            f"{pair(e, 'sets-of-densities', 'crashes')}, estimate lost "
            f"{pair(e, 'sets-of-densities', 'estimates_lost')}, mean distance "
            f"{pair(e, 'sets-of-densities', 'mean_distance', 100.0)} cm; ekf crashes "
            f"{pair(e, 'ekf', 'crashes')}, deep-violation runs "
            f"{pair(e, 'ekf', 'deep_violation_runs')}; ekf-margin crashes "
            f"{pair(e, 'ekf-margin', 'crashes')}, runs below s "
            f"{pair(e, 'ekf-margin', 'runs_with_violation')}")
    return "In short: " + "; ".join(parts) + "."


def replace_between(page: str, marker: str, text: str) -> str:
    """``page`` with the text between ``<!-- marker:start -->`` and ``:end`` replaced."""
    head, rest = page.split(f"<!-- {marker}:start -->\n", 1)
    _, tail = rest.split(f"<!-- {marker}:end -->", 1)
    return f"{head}<!-- {marker}:start -->\n{text}\n<!-- {marker}:end -->{tail}"


def bench_module():
    """``benchmarks/bench_hard_states.py`` as a module (it is a script, not a package)."""
    import importlib.util
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    spec = importlib.util.spec_from_file_location("bench_hard_states",
                                                  ROOT / "benchmarks" / "bench_hard_states.py")
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    return module


def page_text(page: str, results: dict) -> str:
    """``page`` with its three generated parts filled in."""
    bench = bench_module()
    hard = json.loads(bench.RESULTS.read_text(encoding="utf-8"))
    page = replace_between(page, "hard-table", bench.table(hard))
    page = replace_between(page, "targets", bench.targets_sentence(hard))
    page = replace_between(page, "horizon-findings", findings(results))
    return replace_between(page, "horizon-table", table(results))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write the JSON and the page")
    args = parser.parse_args()
    results = compare()
    print(table(results))
    if args.write:
        OUT.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
        PAGE.write_text(page_text(PAGE.read_text(encoding="utf-8"), results),
                        encoding="utf-8")
        print(f"written {OUT} and {PAGE}")


if __name__ == "__main__":
    main()
