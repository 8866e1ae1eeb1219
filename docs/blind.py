"""The one-configuration table and the error-timescale sweep (``docs/blind.md``).

One configuration per controller family, chosen before these seeds were run by one
rule on the committed frontiers of seeds 20000–20199 (``docs/blind.md`` says which),
run on the held-out seeds 40000–40199 of every scenario (``docs/results/blind-*``)
and along the bias's switching period ``T`` (``docs/results/timescale-T*``).

Per family and scenario: runs below ``s`` (Wilson 95 %), crashes, halts (estimate
lost), *failed* runs (below ``s``, crashed or halted: the run did not do its job
safely), mean distance (BCa bootstrap 95 % over runs) and containment of the truth
in the controller's own ``3σ`` set. Each family's worst scenario is the one with the
most failed runs.

Run: ``python docs/blind.py`` prints the tables; ``--write`` puts them into
``docs/blind.md``, writes ``docs/results/timescale.json`` and the figure
``docs/figures/timescale.png``.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

from solvers.experiments._stats import bootstrap_mean_interval, wilson_interval

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGE = ROOT / "docs" / "blind.md"
SCENARIOS = ("paper", "switching", "adversarial", "landmark-bias", "drift")
PERIODS = (1, 3, 10, 30, 100, 300)
FAMILIES = ("sets-of-densities", "ekf", "ekf-margin", "multi-stage")


def runs_of(folder: str) -> dict[str, list[dict[str, str]]]:
    """The rows of ``folder/runs.csv`` by controller."""
    out: dict[str, list[dict[str, str]]] = {}
    with (RESULTS / folder / "runs.csv").open(encoding="utf-8") as handle:
        for row in csv.DictReader(handle):
            out.setdefault(row["controller"], []).append(row)
    return out


def metrics(rows: list[dict[str, str]]) -> dict:
    """Counts, rates and intervals of one controller's runs."""
    n = len(rows)
    below = sum(r["violation"] == "True" for r in rows)
    crashes = sum(r["crash"] == "True" for r in rows)
    halted = sum(int(r["estimate_lost_step"]) >= 0 for r in rows)
    failed = sum(r["violation"] == "True" or r["crash"] == "True"
                 or int(r["estimate_lost_step"]) >= 0 for r in rows)
    dist = [100 * float(r["mean_distance [m]"]) for r in rows]
    cont = [float(r["containment_rate [fraction]"]) for r in rows]
    return {"runs": n, "below": below, "below_ci": wilson_interval(below, n),
            "failed": failed, "failed_ci": wilson_interval(failed, n), "crashes": crashes,
            "halted": halted, "mean_distance": float(np.mean(dist)),
            "mean_distance_ci": bootstrap_mean_interval(dist),
            "containment": float(np.mean(cont))}


def _row(family: str, scenario: str, m: dict) -> str:
    lo, hi = m["below_ci"]
    flo, fhi = m["failed_ci"]
    dlo, dhi = m["mean_distance_ci"]
    return (f"| {family} | {scenario} | {m['runs']} | {100 * m['below'] / m['runs']:.1f} "
            f"[{100 * lo:.1f}, {100 * hi:.1f}] | {m['crashes']} | {m['halted']} "
            f"| {100 * m['failed'] / m['runs']:.1f} [{100 * flo:.1f}, {100 * fhi:.1f}] "
            f"| {m['mean_distance']:.2f} [{dlo:.2f}, {dhi:.2f}] | {100 * m['containment']:.1f} % |")


HEAD = ("| family | scenario | runs | runs below s [%] | crashes | halted | failed [%] "
        "| mean distance [cm] | truth in own 3σ set |\n"
        "| :--- | :--- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")


#: The tuning frontiers (seeds 20000-20199) the rule is applied to on every scenario.
TUNING_ALL = ("frontier-paper", "frontier-switching", "tune-adversarial", "tune-landmark-bias",
              "tune-drift")


def family_runs(prefix: str = "blind") -> dict[str, dict[str, list[dict[str, str]]]]:
    """Per scenario and family, the rows of ``PREFIX-SCENARIO``; a family not run there
    (its configuration unchanged) keeps the rows of ``blind-SCENARIO``."""
    out = {}
    for sc in SCENARIOS:
        if not (RESULTS / f"blind-{sc}" / "runs.csv").exists():
            continue
        data = runs_of(f"blind-{sc}")
        if prefix != "blind" and (RESULTS / f"{prefix}-{sc}" / "runs.csv").exists():
            data.update(runs_of(f"{prefix}-{sc}"))
        out[sc] = data
    return out


def rule_on_every_scenario():
    """``setnmpc select`` on every tuning frontier committed: the choice per family."""
    from solvers.experiments._select import load_frontiers, select_configurations

    folders = [RESULTS / f for f in TUNING_ALL if (RESULTS / f / "frontier.json").exists()]
    return select_configurations(load_frontiers(folders))


def rule_table() -> str:
    from solvers.experiments._select import selection_table

    return selection_table(rule_on_every_scenario(), "below_s", "mean_distance")


def blind_table(prefix: str = "blind") -> tuple[str, str]:
    """The full table (family × scenario) and the worst-scenario table."""
    data = family_runs(prefix)
    rows, worst = [], []
    for family in FAMILIES:
        per = {sc: metrics(d[family]) for sc, d in data.items() if family in d}
        rows += [_row(family, sc, m) for sc, m in per.items()]
        if per:
            sc = max(per, key=lambda s: (per[s]["failed"], per[s]["below"]))
            worst.append(_row(family, sc, per[sc]))
    return HEAD + "\n" + "\n".join(rows), HEAD + "\n" + "\n".join(worst)


def worst_scenarios(prefix: str = "blind") -> dict[str, tuple[str, dict]]:
    """Each family's worst scenario (most failed runs) and its metrics."""
    data = family_runs(prefix)
    out = {}
    for family in FAMILIES:
        per = {sc: metrics(d[family]) for sc, d in data.items() if family in d}
        if per:
            sc = max(per, key=lambda s: (per[s]["failed"], per[s]["below"]))
            out[family] = (sc, per[sc])
    return out


def verdict_sentence(prefix: str = "blind") -> str:
    """The goal of the one-configuration table, checked on the worst scenarios: the set
    family's worst is safer (failed-run intervals apart) at equal or smaller mean
    distance than every baseline family's worst."""
    worst = worst_scenarios(prefix)
    if "sets-of-densities" not in worst:
        return ""
    count = len({sc for sc in SCENARIOS if (RESULTS / f"blind-{sc}" / "runs.csv").exists()})
    parts = [f"{family} on `{sc}` ({100 * m['failed'] / m['runs']:.1f} % of runs failed, "
             f"{m['mean_distance']:.2f} cm)" for family, (sc, m) in worst.items()]
    mine = worst["sets-of-densities"][1]
    safer, closer = [], []
    for family, (_, m) in worst.items():
        if family == "sets-of-densities":
            continue
        if mine["failed_ci"][1] < m["failed_ci"][0]:
            safer.append(family)
        if mine["mean_distance"] <= m["mean_distance"]:
            closer.append(family)
    baselines = [f for f in worst if f != "sets-of-densities"]
    met = len(safer) == len(closer) == len(baselines)
    head = (f"Worst scenario of each family over the {count} scenarios run: "
            + "; ".join(parts) + ".")
    if met:
        return head + (" The goal is met: the set family's worst is safer than every "
                       "baseline's, no further from the wall.")
    return (head + " The goal (the set family's worst scenario safer than every baseline's, "
            "intervals apart, at equal or smaller mean distance) is not met: its worst is "
            f"safer than that of {', '.join(safer) or 'no baseline'} and no further from the "
            f"wall than that of {', '.join(closer) or 'no baseline'}.")


def readme_sentence(prefix: str = "blind") -> str:
    """The README's line on the one-configuration table: each family's worst scenario."""
    worst = worst_scenarios(prefix)
    parts = [f"{family}'s is `{sc}`, {100 * m['failed'] / m['runs']:.1f} % of runs failed at "
             f"{m['mean_distance']:.2f} cm" for family, (sc, m) in worst.items()]
    where = ("the tuning frontiers of all five scenarios" if prefix == "blind2"
             else "the tuning frontiers of `paper` and `switching`")
    return (f"With one configuration per family, chosen by one rule on {where} (seeds "
            "20000–20199) and run on held-out seeds 40000–40199 of every scenario, the worst "
            "scenario decides: " + "; ".join(parts) + ".")


def timescale_record() -> dict:
    """Per period ``T`` and family: runs below s, failed runs, mean distance."""
    out: dict = {"periods": [], "families": {f: [] for f in FAMILIES}}
    for period in PERIODS:
        folder = f"timescale-T{period}"
        if not (RESULTS / folder / "runs.csv").exists():
            continue
        out["periods"].append(period)
        data = runs_of(folder)
        for family in FAMILIES:
            m = metrics(data[family])
            seeds = [int(r["seed"]) for r in data[family]]
            out["families"][family].append(
                {"period": period, "runs": m["runs"], "seeds": [min(seeds), max(seeds)],
                 "below": m["below"],
                 "below_ci": m["below_ci"], "failed": m["failed"],
                 "mean_distance": m["mean_distance"],
                 "mean_distance_ci": m["mean_distance_ci"]})
    return out


def timescale_table(record: dict) -> str:
    lines = ["| family | " + " | ".join(f"T = {p}" for p in record["periods"]) + " |",
             "| :--- | " + " | ".join("---:" for _ in record["periods"]) + " |"]
    for family, points in record["families"].items():
        cells = [f"{100 * p['below'] / p['runs']:.1f} % / {p['mean_distance']:.2f}"
                 for p in points]
        lines.append(f"| {family} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def timescale_sentence(record: dict) -> str:
    """Per family, the range of runs below s and of mean distance over the periods run."""
    if not record["periods"]:
        return ""
    parts = []
    for family, points in record["families"].items():
        rates = [100 * p["below"] / p["runs"] for p in points]
        dists = [p["mean_distance"] for p in points]
        parts.append(f"{family} {min(rates):.1f}–{max(rates):.1f} % of runs below `s` at "
                     f"{min(dists):.2f}–{max(dists):.2f} cm")
    periods = ", ".join(str(p) for p in record["periods"])
    return f"Over T = {periods}: " + "; ".join(parts) + "."


def timescale_readme(record: dict) -> str:
    """The README's line: the sweep, its runs and seeds, and :func:`timescale_sentence`."""
    if not record["periods"]:
        return ""
    points = [p for pts in record["families"].values() for p in pts]
    runs = {p["runs"] for p in points}
    seeds = {tuple(p["seeds"]) for p in points}
    if len(runs) != 1 or len(seeds) != 1:
        raise ValueError("the timescale campaigns ran different runs or seeds")
    (n,), ((first, last),) = runs, seeds
    return (f"The error-timescale sweep ([figure](figures/timescale.png); the steering "
            f"bias redrawn in its bound every T steps, every family at the rule's one "
            f"configuration, {n} runs per period on seeds {first}–{last}). "
            + timescale_sentence(record))


def timescale_figure(record: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    for family, points in record["families"].items():
        t = [p["period"] for p in points]
        rate = [100 * p["below"] / p["runs"] for p in points]
        lo = [100 * p["below_ci"][0] for p in points]
        hi = [100 * p["below_ci"][1] for p in points]
        line, = ax1.plot(t, rate, "o-", label=family)
        ax1.fill_between(t, lo, hi, color=line.get_color(), alpha=0.15)
        ax2.plot(t, [p["mean_distance"] for p in points], "o-", color=line.get_color())
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_xlabel("steps between bias changes T")
        ax.grid(alpha=0.3)
    ax1.set_ylabel("runs below s [%] (Wilson 95 %)")
    ax2.set_ylabel("mean distance to the wall [cm]")
    ax1.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def _replace(text: str, name: str, table: str) -> str:
    start, end = f"<!-- table {name} -->", f"<!-- end {name} -->"
    if start not in text or end not in text:
        return text
    head, rest = text.split(start, 1)
    return head + start + "\n" + table + "\n" + end + rest.split(end, 1)[1]


def main() -> None:
    full, worst = blind_table()
    record = timescale_record()
    if "--write" not in sys.argv:
        print(full, worst, timescale_table(record), sep="\n\n")
        return
    if record["periods"]:
        (RESULTS / "timescale.json").write_text(json.dumps(record, indent=1) + "\n",
                                                encoding="utf-8")
        timescale_figure(record, ROOT / "docs" / "figures" / "timescale.png")
    text = PAGE.read_text(encoding="utf-8")
    blocks = [("blind", full), ("worst", worst), ("verdict", verdict_sentence()),
              ("timescale", timescale_table(record)),
              ("timescale verdict", timescale_sentence(record)), ("rule-all", rule_table())]
    second = any((RESULTS / f"blind2-{sc}" / "runs.csv").exists() for sc in SCENARIOS)
    if second:
        full2, worst2 = blind_table("blind2")
        blocks += [("blind2", full2), ("worst2", worst2), ("verdict2", verdict_sentence("blind2"))]
    for name, table in blocks:
        text = _replace(text, name, table)
    PAGE.write_text(text, encoding="utf-8")
    readme = ROOT / "docs" / "verdicts.md"  # the README's earlier verdict, moved there
    text = _replace(readme.read_text(encoding="utf-8"), "blind-readme",
                    readme_sentence("blind2" if second else "blind"))
    readme.write_text(_replace(text, "timescale-readme", timescale_readme(record)),
                      encoding="utf-8")
    print(f"wrote {PAGE}, docs/results/timescale.json, docs/figures/timescale.png")


if __name__ == "__main__":
    main()
