"""Frontiers on fresh seeds: structured sets against the strongest baselines (``docs/fresh.md``).

The frontiers ``docs/results/fresh-SCENARIO`` (seeds 40000–40199, never used for
tuning) of ``landmark-bias``, ``adversarial`` and ``drift``: the set family with the
error model the scenario's documentation says the user knows (``Constant`` landmark
offsets, ``Constant`` bias, ``Drift`` bias), ekf-margin, multi-stage, the EKF with the
landmark offsets as constant states (``ekf-offsets``, landmark-bias) and ekf-margin
with a near-constant bias state (σ_b = 0.01 d_max, ``fresh-SCENARIO-walk001``, the
same seeds and disturbances). And those of ``paper`` and ``switching`` (the per-step
error of both presets), whose goal is to be no worse than today's set curves: each
fresh set curve against the same curve of the committed tuning frontier
``docs/results/frontier-SCENARIO`` (seeds 20000–20199) at equal mean distance; on
``switching`` both EKF families run with the random walk tuned for it as well
(σ_b = 0.03 d_max, ``fresh-switching-walk003``).

The goal checked per constant-or-slow scenario: a set curve whose least conservative
point with at most 5 % of runs below ``s`` is *safer* at equal mean distance than every
baseline curve (:func:`~solvers.experiments._stats.curve_comparison`: its Wilson
interval entirely below the baseline's interpolated one) with the truth in its own
``3σ`` set on at least 99.9 % of steps. Each curve's operating point is shown too, so
the distance a family gives up at the same safety level can be read off.

Run: ``python docs/fresh.py`` prints the tables; ``--write`` puts them into
``docs/fresh.md`` and the ``fresh-readme`` block of ``docs/verdicts.md`` (the
README's before round three) and draws
``docs/figures/fresh-SCENARIO.png`` (every curve of the scenario, the near-constant
EKF's included) and ``docs/figures/fresh-all.png`` (every scenario's runs below ``s``,
one panel each).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

from solvers.experiments._stats import curve_comparison, operating_points
from solvers.experiments._tables import (
    comparison_tables,
    frontier_table,
    operating_point_table,
)

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGE = ROOT / "docs" / "fresh.md"
VERDICTS = ROOT / "docs" / "verdicts.md"
#: Every fresh-seed frontier in one figure (in docs/verdicts.md).
PANELS = ROOT / "docs" / "figures" / "fresh-all.png"
SCENARIOS = ("landmark-bias", "adversarial", "drift")
#: Scenarios with the per-step error of the presets: goal "no worse than today's set curves".
NOMINAL = ("paper", "switching")
#: Every fresh-seed scenario, in the page's order.
ALL = NOMINAL + SCENARIOS
#: How a set curve of the tuning frontier (seeds 20000-20199) is labelled beside the fresh one.
TUNING = "{} (seeds 20000-20199)"
#: Folders run on the same seeds with another EKF random walk: suffix -> sigma_b / d_max.
WALKS = {"walk001": "0.01", "walk003": "0.03"}
#: How a merged curve of a ``fresh-SCENARIO-walkNNN`` folder is labelled.
WALK_LABEL = "{curve} (sigma_b={sigma} d_max)"
#: The near-constant EKF's curve label (from ``fresh-SCENARIO-walk001``).
NEAR_CONSTANT = WALK_LABEL.format(curve="ekf-margin", sigma=WALKS["walk001"])
#: The EKF baselines with the random walk tuned for ``switching`` (``fresh-switching-walk003``).
TUNED_WALK = tuple(WALK_LABEL.format(curve=c, sigma=WALKS["walk003"])
                   for c in ("ekf-margin", "multi-stage"))
SET_CURVES = ("sets-of-densities (filter_gain=combined)", "sets-of-densities (filter_gain=kalman)")
BASELINES = ("ekf-margin", "multi-stage", "ekf-offsets", NEAR_CONSTANT, *TUNED_WALK)
#: Containment the goal asks of the set curve's operating point.
CONTAINMENT_GOAL = 0.999


def present(scenarios: tuple[str, ...] = ALL) -> list[str]:
    """Those of ``scenarios`` whose fresh-seed frontier has been run (in order)."""
    return [sc for sc in scenarios if (RESULTS / f"fresh-{sc}" / "frontier.json").exists()]


def _load(folder: str) -> dict:
    return json.loads((RESULTS / folder / "frontier.json").read_text(encoding="utf-8"))


def record(scenario: str) -> dict:
    """The scenario's frontier with the curves of its other-random-walk folders
    (``fresh-SCENARIO-walkNNN``, same seeds) merged in, each labelled with its σ_b."""
    rec = _load(f"fresh-{scenario}")
    for suffix, sigma in WALKS.items():
        folder = f"fresh-{scenario}-{suffix}"
        if not (RESULTS / folder / "frontier.json").exists():
            continue
        other = _load(folder)
        if (other["seed"], other["runs"]) != (rec["seed"], rec["runs"]):
            raise ValueError(f"{folder} ran other seeds than fresh-{scenario}")
        extra = [{**p, "curve": WALK_LABEL.format(curve=p["curve"], sigma=sigma),
                  "folder": f"../{folder}/" + p["folder"]} for p in other["points"]]
        rec = {**rec, "points": list(rec["points"]) + extra}
    return rec


def containment(scenario: str, point: dict) -> float:
    """Mean over runs of the fraction of steps with the truth in the controller's 3σ set
    (a merged point's folder, ``../fresh-SCENARIO-walkNNN/...``, resolves from the
    scenario's folder)."""
    path = RESULTS / f"fresh-{scenario}" / point["folder"] / "runs.csv"
    with path.open(encoding="utf-8") as handle:
        rates = [float(r["containment_rate [fraction]"]) for r in csv.DictReader(handle)
                 if r["controller"] == point["controller"]]
    return float(np.mean(rates))


def verdict(rec: dict, op: dict, base: str) -> str:
    """The set curve's point ``op`` against the curve ``base`` at equal mean distance.

    Inside ``base``'s distance range: :func:`curve_comparison`'s verdict (``"safer"``,
    ``"overlap"``, ``"less safe"``). Nearer the wall than every ``base`` point: compared
    with the nearest one, ``"safer, nearer the wall"`` when the point's interval lies
    entirely below that point's (it then dominates the whole curve: fewer runs below
    ``s`` at a smaller distance), else ``"not compared (nearer)"``. Further than every
    point: ``"not compared (further)"`` (more distance is no dominance).
    """
    found = [c for c in curve_comparison(rec, op["curve"], base) if c["knobs"] == op["knobs"]]
    if found:
        return str(found[0]["verdict"])
    pts = sorted((p for p in rec["points"] if p["curve"] == base),
                 key=lambda p: p["mean_distance"]["value"])
    if op["mean_distance"]["value"] < pts[0]["mean_distance"]["value"]:
        if op["below_s"]["high"] < pts[0]["below_s"]["low"]:
            return "safer, nearer the wall"
        return "not compared (nearer)"
    return "not compared (further)"


SAFER = ("safer", "safer, nearer the wall")
#: How the README words each verdict of a set point against a baseline curve.
WORDS = {"safer": "safer than {}", "less safe": "less safe than {}",
         "overlap": "not separated from {}",
         "safer, nearer the wall": "safer than {} and nearer the wall than any of its points",
         "not compared (further)": "further from the wall than every {} point",
         "not compared (nearer)": "nearer the wall than every {} point (intervals not apart)"}


def goal_rows(scenario: str) -> list[dict]:
    """Per set curve: its ≤ 5 % point, containment, and the verdict against each baseline."""
    rec = record(scenario)
    ops = operating_points(rec)
    curves = {p["curve"] for p in rec["points"]}
    out = []
    for curve in SET_CURVES:
        if curve not in curves:
            continue
        op = ops.get(curve)
        row: dict = {"curve": curve, "point": op, "verdicts": {}, "distance_gap": {}}
        row["containment"] = None if op is None else containment(scenario, op)
        for base in BASELINES:
            if base not in curves:
                continue
            row["verdicts"][base] = "–" if op is None else verdict(rec, op, base)
            bop = ops.get(base)
            row["distance_gap"][base] = (None if op is None or bop is None else
                                         100 * (op["mean_distance"]["value"]
                                                - bop["mean_distance"]["value"]))
        row["met"] = (op is not None and row["containment"] >= CONTAINMENT_GOAL
                      and all(v in SAFER for v in row["verdicts"].values()))
        out.append(row)
    return out


def goal_table() -> str:
    """One row per scenario and set curve: the goal's checks, from the files."""
    head = ("| scenario | set curve | its ≤ 5 % point | runs below s [%] | mean distance [cm] "
            "| truth in own 3σ set | at equal distance vs each baseline | its distance minus "
            "each baseline's ≤ 5 % point [cm] | goal met |\n"
            "| :--- | :--- | :--- | ---: | ---: | ---: | :--- | :--- | :--- |")
    lines = [head]
    for sc in present(SCENARIOS):
        for row in goal_rows(sc):
            op = row["point"]
            verdicts = "; ".join(f"{b}: {v}" for b, v in row["verdicts"].items())
            gaps = "; ".join(f"{b}: {'–' if g is None else f'{g:+.2f}'}"
                             for b, g in row["distance_gap"].items())
            if op is None:
                lines.append(f"| {sc} | {row['curve']} | none ≤ 5 % | – | – | – | {verdicts} "
                             f"| {gaps} | no |")
                continue
            knob = ", ".join(f"{k}={v}" for k, v in op["knobs"].items())
            lines.append(f"| {sc} | {row['curve']} | {knob} | {100 * op['below_s']['value']:.1f} "
                         f"| {100 * op['mean_distance']['value']:.2f} "
                         f"| {100 * row['containment']:.2f} % | {verdicts} | {gaps} "
                         f"| {'yes' if row['met'] else 'no'} |")
    return "\n".join(lines)


def containment_table() -> str:
    """Per scenario and curve: the truth in the controller's own 3σ set at its ≤ 5 % point."""
    lines = ["| scenario | curve | its ≤ 5 % point | truth in own 3σ set |",
             "| :--- | :--- | :--- | ---: |"]
    for sc in present():
        for curve, op in operating_points(record(sc)).items():
            if op is None:
                lines.append(f"| {sc} | {curve} | none ≤ 5 % | – |")
                continue
            knob = ", ".join(f"{k}={v}" for k, v in op["knobs"].items())
            lines.append(f"| {sc} | {curve} | {knob} | {100 * containment(sc, op):.2f} % |")
    return "\n".join(lines)


def comparisons(scenario: str) -> str:
    """Every set curve against every baseline curve at equal mean distance."""
    return comparison_tables(record(scenario), SET_CURVES, BASELINES)


def with_tuning_curves(scenario: str) -> dict:
    """The fresh frontier of ``scenario`` with the set curves of its committed tuning
    frontier (``frontier-SCENARIO``, seeds 20000–20199) merged in under :data:`TUNING`."""
    rec = record(scenario)
    old = _load(f"frontier-{scenario}")
    if old["runs"] != rec["runs"] or old["safety_distance"] != rec["safety_distance"]:
        raise ValueError(f"frontier-{scenario} ran other runs or s than fresh-{scenario}")
    extra = [{**p, "curve": TUNING.format(p["curve"]),
              "folder": f"../frontier-{scenario}/" + p["folder"]}
             for p in old["points"] if p["curve"] in SET_CURVES]
    return {**rec, "points": list(rec["points"]) + extra}


def nominal_rows(scenario: str) -> list[dict]:
    """Per fresh set curve: each point against the same curve on the tuning seeds.

    ``same`` is the tuning frontier's point with the same knobs (or ``None``),
    ``verdict`` the point's :func:`curve_comparison` verdict against the tuning curve
    interpolated to its mean distance (``None`` outside that curve's range). A curve is
    *no worse* when none of its points is ``"less safe"``.
    """
    rec = with_tuning_curves(scenario)
    out = []
    for curve in SET_CURVES:
        mine = [p for p in rec["points"] if p["curve"] == curve]
        old = [p for p in rec["points"] if p["curve"] == TUNING.format(curve)]
        if not mine or not old:
            continue
        found = {json.dumps(c["knobs"], sort_keys=True): c["verdict"]
                 for c in curve_comparison(rec, curve, TUNING.format(curve))}
        points = []
        for p in sorted(mine, key=lambda p: p["mean_distance"]["value"]):
            key = json.dumps(p["knobs"], sort_keys=True)
            same = [q for q in old if json.dumps(q["knobs"], sort_keys=True) == key]
            points.append({"point": p, "same": same[0] if same else None,
                           "verdict": found.get(key)})
        out.append({"curve": curve, "points": points,
                    "no_worse": all(q["verdict"] != "less safe" for q in points)})
    return out


def _rate(p: dict) -> str:
    b = p["below_s"]
    return f"{100 * b['value']:.1f} [{100 * b['low']:.1f}, {100 * b['high']:.1f}]"


def nominal_table() -> str:
    """Per scenario, set curve and point: the fresh seeds against the tuning seeds."""
    lines = ["| scenario | set curve | knob | runs below s [%], seeds 40000– "
             "| same knob, seeds 20000– | mean distance [cm], 40000– / 20000– "
             "| at equal distance vs the 20000– curve |",
             "| :--- | :--- | :--- | ---: | ---: | ---: | :--- |"]
    for sc in present(NOMINAL):
        for row in nominal_rows(sc):
            for q in row["points"]:
                p, same = q["point"], q["same"]
                k, v = next(iter(p["knobs"].items()))   # the curve's knob (the rest: its label)
                knob = f"{k}={v}"
                dist = f"{100 * p['mean_distance']['value']:.2f}"
                if same is not None:
                    dist += f" / {100 * same['mean_distance']['value']:.2f}"
                lines.append(f"| {sc} | {row['curve']} | {knob} | {_rate(p)} "
                             f"| {'–' if same is None else _rate(same)} | {dist} "
                             f"| {q['verdict'] or 'not compared (outside its range)'} |")
    return "\n".join(lines)


def _op_text(sc: str, curve: str, op: dict) -> str:
    return (f"{curve} {100 * op['below_s']['value']:.1f} % at "
            f"{100 * op['mean_distance']['value']:.2f} cm (truth in its 3σ set "
            f"{100 * containment(sc, op):.1f} %)")


def readme_sentence() -> str:
    """The README's bullets: per scenario, each family's least conservative point with
    at most 5 % of runs below ``s``, the verdicts at equal distance, the goal."""
    lines = []
    for sc in present():
        rec = record(sc)
        ops = {c: p for c, p in operating_points(rec).items() if p is not None}
        sets = [r for r in goal_rows(sc) if r["point"] is not None]
        best = min(sets, key=lambda r: r["point"]["mean_distance"]["value"]) if sets else None
        bases = "; ".join(_op_text(sc, c, p) for c, p in ops.items() if c in BASELINES)
        if best is None:
            mine = "no set point has ≤ 5 % of runs below `s`"
            verdicts = ""
        else:
            curve = best["curve"].replace("sets-of-densities ", "sets ")
            mine = _op_text(sc, curve, best["point"])
            verdicts = (" At that distance it is " + "; ".join(
                WORDS[v].format(b) for b, v in best["verdicts"].items()) + ".")
        if sc in NOMINAL:
            rows = nominal_rows(sc)
            met = bool(rows) and all(r["no_worse"] for r in rows)
            goal = (f"Against the same set curves on seeds 20000–20199 at equal distance: "
                    f"{'no point less safe' if met else 'a point less safe'}; goal (no worse "
                    f"than today's set curves) {'met' if met else 'not met'}.")
        else:
            met = any(r["met"] for r in goal_rows(sc))
            goal = f"Goal {'met' if met else 'not met'}."
        lines.append(f"* **`{sc}`**, least conservative point with ≤ 5 % of runs below `s`: "
                     f"{mine}; {bases}.{verdicts} {goal}")
    return "\n".join(lines)


def _replace(text: str, name: str, body: str) -> str:
    """``text`` with the block between ``<!-- table NAME -->`` and ``<!-- end NAME -->``
    replaced by ``body``."""
    start, end = f"<!-- table {name} -->", f"<!-- end {name} -->"
    if start not in text or end not in text:
        raise ValueError(f"the page has no block {name!r}")
    head, rest = text.split(start, 1)
    return head + start + "\n" + body + "\n" + end + rest.split(end, 1)[1]


def blocks() -> dict[str, str]:
    """The generated blocks of ``docs/fresh.md`` by name."""
    out = {"fresh-goal": goal_table(),
           "fresh-containment": containment_table(),
           "fresh-operating": operating_point_table(
               {sc: record(sc) for sc in present()})}
    if present(NOMINAL):
        out["fresh-nominal"] = nominal_table()
    for sc in present():
        out[f"fresh-{sc}"] = frontier_table(record(sc))
        out[f"fresh-{sc}-comparisons"] = comparisons(sc)
    return out


def main() -> None:
    made = blocks()
    if "--write" not in sys.argv:
        for name, body in made.items():
            print(f"## {name}\n\n{body}\n")
        print(readme_sentence())
        return
    text = PAGE.read_text(encoding="utf-8")
    for name, body in made.items():
        text = _replace(text, name, body)
    PAGE.write_text(text, encoding="utf-8")
    from solvers.experiments._frontier_plots import plot_frontier, plot_frontier_panels

    for sc in present():
        plot_frontier(record(sc), ROOT / "docs" / "figures" / f"fresh-{sc}.png")
    plot_frontier_panels({sc: record(sc) for sc in present()}, PANELS,
                         title="Frontiers on seeds 40000–40199 (no knob tuned on them); "
                         "points labelled with the curve's knob (κ)")
    verdicts = VERDICTS.read_text(encoding="utf-8")
    VERDICTS.write_text(_replace(verdicts, "fresh-readme", readme_sentence()), encoding="utf-8")


if __name__ == "__main__":
    main()
