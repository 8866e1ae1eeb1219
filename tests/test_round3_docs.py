"""docs/round3.md: its table and prose re-derived from the frontier folders' runs files."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from .scripts import load_script

ROOT = Path(__file__).resolve().parent.parent
PAGE = (ROOT / "docs" / "round3.md").read_text(encoding="utf-8")
RESULTS = ROOT / "docs" / "results"


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval, written out here (not the library's)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _points(folder: str):
    root = RESULTS / folder
    for point in json.loads((root / "frontier.json").read_text())["points"]:
        with (root / point["folder"] / "runs.csv").open(newline="") as handle:
            yield point, list(csv.DictReader(handle))


def _mean_distance(rows) -> float:
    return float(np.mean([float(r["mean_distance [m]"]) for r in rows]))


FOLDERS = sorted(p.name for p in RESULTS.glob("round3-*") if p.is_dir())


def test_every_round_three_folder_has_its_table():
    assert len(FOLDERS) >= 5
    for folder in FOLDERS:
        assert f"<!-- table {folder} -->" in PAGE, folder


TUNE3 = sorted(p.name for p in RESULTS.glob("tune3-*") if (p / "frontier.json").exists())


@pytest.mark.parametrize("folder, seed", [*((f, 50000) for f in FOLDERS),
                                          *((f, 20000) for f in TUNE3)])
def test_the_tables_match_the_runs(folder, seed):
    """Every frontier's table (round three on 50000-50199, the learned tuning frontiers
    on 20000-20199), each row re-derived from its runs file."""
    assert f"--runs 200 --seed {seed} --out docs/results/{folder}" in PAGE
    for point, rows in _points(folder):
        below = sum(int(r["violation_steps"]) > 0 for r in rows)
        lo, hi = _wilson(below, len(rows))
        knob = ", ".join(f"{k} {v}" for k, v in point["knobs"].items())
        line = (f"| {point['controller']} | {knob} | {len(rows)} | {below} "
                f"({100 * below / len(rows):.1f} %) | {100 * lo:.1f}–{100 * hi:.1f} % | "
                f"{100 * _mean_distance(rows):.2f} |")
        assert line in PAGE, line
        assert {int(r["seed"]) for r in rows} == set(range(seed, seed + 200))


def test_the_comparison_with_round_two_is_the_files():
    def at(folder, kappa):
        return {p["controller"]: f"{100 * _mean_distance(rows):.2f}"
                for p, rows in _points(folder) if kappa in p["knobs"].values()}

    new, old = at("round3-landmark-bias-baselines", 3.5), at("fresh-landmark-bias", 3.5)
    assert (f"keep {new['ekf-margin']} and {new['multi-stage']} cm from the wall" in PAGE)
    assert f"against {old['ekf-margin']} and {old['multi-stage']} cm" in PAGE


def test_the_one_configuration_table_is_the_files():
    block = PAGE.split("<!-- table one-configuration -->")[1].split("<!-- end")[0]
    lines = [ln for ln in block.strip().splitlines()[2:] if ln.startswith("| ")]
    points = {"sets-of-densities": ("set-one", {"set_kappa": 3.0, "filter_gain": "kalman"}),
              "ekf-margin": ("baselines", {"margin_kappa": 3.5}),
              "multi-stage": ("baselines", {"multistage_kappa": 3.5})}
    header = [c.strip() for c in block.strip().splitlines()[0].strip("|").split("|")]
    assert header == ["scenario", *points]
    scenarios = [ln.strip("|").split("|")[0].strip() for ln in lines]
    have = [f.removeprefix("round3-").removesuffix("-set-one") for f in FOLDERS
            if f.endswith("-set-one")]
    assert sorted(scenarios) == sorted(have) and len(scenarios) >= 3
    for line in lines:
        cells = [c.strip() for c in line.strip("|").split("|")]
        for cell, (controller, (suffix, knobs)) in zip(cells[1:], points.items(), strict=True):
            folder = f"round3-{cells[0]}-{suffix}"
            found = [rows for p, rows in _points(folder)
                     if p["controller"] == controller and p["knobs"] == knobs] if (
                RESULTS / folder / "frontier.json").exists() else []
            if not found:
                assert cell == "—"
                continue
            rows = found[0]
            below = sum(int(r["violation_steps"]) > 0 for r in rows)
            lo, hi = _wilson(below, len(rows))
            assert cell == (f"{below}/{len(rows)} [{100 * lo:.1f}–{100 * hi:.1f} %] at "
                            f"{100 * _mean_distance(rows):.2f} cm"), (cells[0], controller)


def test_the_learned_against_carried_sentence_is_the_files():
    def one(folder):
        (rows,) = [rows for _, rows in _points(folder)]
        return sum(int(r["violation_steps"]) > 0 for r in rows), 100 * _mean_distance(rows)

    (b_c, d_c), (b_l, d_l) = one("round3-adversarial-set-one-carried"), one(
        "round3-adversarial-set-one")
    text = " ".join(PAGE.split())
    assert (f"from {b_c} runs of 200 below `s` at {d_c:.2f} cm to {b_l} at {d_l:.2f} cm" in text)
    assert b_l < b_c and 0.5 < d_l - d_c < 1.5  # "safer, and about 1 cm further"


def test_learning_the_offsets_changes_no_run_on_fresh_seeds():
    def metrics(folder):
        (rows,) = [rows for _, rows in _points(folder)]
        return {r["seed"]: {k: v for k, v in r.items()
                            if "seconds" not in k and k not in ("campaign", "goal_step")}
                for r in rows}

    assert metrics("round3-landmark-bias-set-one") == metrics(
        "round3-landmark-bias-set-one-carried")
    assert "On `landmark-bias` learning the offsets changes no run" in " ".join(PAGE.split())


# ---------------------------------------------------------------------------------------
# The README's verdict table and the verdicts page's round-three section, re-derived here
# from the runs files with this file's own interval arithmetic and dominance rule.

README = (ROOT / "README.md").read_text(encoding="utf-8")
VERDICTS = (ROOT / "docs" / "verdicts.md").read_text(encoding="utf-8")
SCENARIOS = ("paper", "switching", "adversarial", "drift", "landmark-bias", "lane")
#: column -> scenario -> (folder suffix, controller, knobs) of its one configuration
COLUMNS = {
    "sets of densities (Kalman gain, κ 2.5)": {sc: (
        "sets-kalman" if sc == "lane" else "sets", "sets-of-densities",
        {"set_kappa": 2.5, "filter_gain": "kalman"}) for sc in SCENARIOS},
    "ekf-margin (κ 3.5)": {sc: ("baselines", "ekf-margin", {"margin_kappa": 3.5})
                           for sc in SCENARIOS},
    "multi-stage (κ 3.5)": {sc: ("baselines", "multi-stage", {"multistage_kappa": 3.5})
                            for sc in SCENARIOS if sc != "lane"},
    "tuned EKF (κ 3.5)": {"switching": ("walk003", "ekf-margin", {"margin_kappa": 3.5}),
                          "adversarial": ("walk001", "ekf-margin", {"margin_kappa": 3.5}),
                          "drift": ("walk001", "ekf-margin", {"margin_kappa": 3.5}),
                          "landmark-bias": ("offsets", "ekf-offsets", {"margin_kappa": 3.5}),
                          "lane": ("walk001", "ekf-margin", {"margin_kappa": 3.5})},
}


def _cell(scenario, spec):
    if spec is None or not (RESULTS / f"round3-{scenario}-{spec[0]}" / "frontier.json").exists():
        return None
    found = [rows for p, rows in _points(f"round3-{scenario}-{spec[0]}")
             if p["controller"] == spec[1] and p["knobs"] == spec[2]]
    if not found:
        return None
    rows = found[0]
    k, n = sum(int(r["violation_steps"]) > 0 for r in rows), len(rows)
    d = np.array([float(r["mean_distance [m]"]) for r in rows])
    half = 1.96 * d.std(ddof=1) / math.sqrt(n)
    return (k, n, *_wilson(k, n), d.mean(), d.mean() - half, d.mean() + half)


def _table_rows(text, marker):
    block = text.split(f"<!-- table {marker} -->")[1].split(f"<!-- end {marker} -->")[0]
    return [[c.strip() for c in ln.strip().strip("|").split("|")]
            for ln in block.strip().splitlines()]


@pytest.mark.parametrize("text", [README, VERDICTS], ids=["README", "verdicts"])
def test_the_verdict_table_is_the_files(text):
    rows = _table_rows(text, "round3-verdict")
    assert rows[0] == ["scenario", *COLUMNS]
    assert [r[0] for r in rows[2:]] == [f"`{sc}`" for sc in SCENARIOS]
    for row, scenario in zip(rows[2:], SCENARIOS, strict=True):
        cells = [_cell(scenario, col.get(scenario)) for col in COLUMNS.values()]

        def beaten(a, b):  # a is beaten by b: safer, intervals apart, or as safe and nearer
            if b[3] < a[2]:
                return True
            apart = a[3] < b[2]
            return not apart and b[6] < a[5]

        have = [c for c in cells if c is not None]
        lost = [c is not None and any(beaten(c, o) for o in have if o is not c) for c in cells]
        for shown, c, is_lost in zip(row[1:], cells, lost, strict=True):
            if c is None:
                assert shown == "—"
                continue
            body = (f"{c[0]}/{c[1]} [{100 * c[2]:.1f}–{100 * c[3]:.1f} %] at "
                    f"{100 * c[4]:.2f} cm [{100 * c[5]:.2f}, {100 * c[6]:.2f}]")
            bold = any(lost) and not is_lost
            assert shown == (f"**{body}**" if bold else body), (scenario, shown)


def test_the_operating_points_are_the_files():
    rows = _table_rows(VERDICTS, "round3-operating-points")[2:]
    expected = []
    for scenario in SCENARIOS:
        curves = {}
        for folder in sorted(p.name for p in RESULTS.glob(f"round3-{scenario}-*")):
            if not (RESULTS / folder / "frontier.json").exists():
                continue
            label = ("{}, carried" if folder.endswith("carried") else
                     "{} (sigma_b=0.01 d_max)" if folder.endswith("walk001") else
                     "{} (sigma_b=0.03 d_max)" if folder.endswith("walk003") else "{}")
            for point, runs in _points(folder):
                below = sum(int(r["violation_steps"]) > 0 for r in runs)
                curves.setdefault(label.format(point["curve"]), []).append(
                    (point["knobs"], below, len(runs), _mean_distance(runs)))
        ops = []
        for curve, pts in curves.items():
            ok = [p for p in pts if p[1] <= 0.05 * p[2]]
            if ok:
                ops.append((curve, *min(ok, key=lambda p: p[3])))
        for curve, knobs, below, n, mean in sorted(ops, key=lambda r: r[4]):
            knob = ", ".join(f"{k} {v}" for k, v in knobs.items())
            expected.append([f"`{scenario}`", curve, knob, f"{below}/{n}", f"{100 * mean:.2f}"])
    assert rows == expected


REMOVALS = sorted(p.name for p in RESULTS.glob("removal-*") if (p / "summary.json").exists())


def _removal_cell(rows):
    below = sum(int(r["violation_steps"]) > 0 for r in rows)
    return below, len(rows), 100 * float(np.mean([float(r["mean_distance [m]"]) for r in rows]))


@pytest.mark.parametrize("scenario", ["paper", "switching", "landmark-bias", "lane"])
def test_the_removal_tables_are_the_files(scenario):
    rows = _table_rows(VERDICTS, f"removals-{scenario}")
    assert rows[0] == ["removed", "sets-of-densities", "ekf-margin"]
    keep = {"sets-of-densities": ("sets", {"set_kappa": 2.5, "filter_gain": "kalman"}),
            "ekf-margin": ("baselines", {"margin_kappa": 3.5})}
    base = {}
    for family, (suffix, knobs) in keep.items():
        folder = _kept_folder(scenario, suffix)
        found = [[r for r in runs if 50000 <= int(r["seed"]) < 50050]
                 for p, runs in (_points(folder) if (RESULTS / folder / "frontier.json")
                                 .exists() else [])
                 if p["controller"] == family and p["knobs"] == knobs]
        base[family] = _removal_cell(found[0]) if found else None
    first = rows[2]
    assert first[0] == "nothing (every cause kept)"
    for shown, family in zip(first[1:], keep, strict=True):
        b = base[family]
        assert shown == ("—" if b is None else f"{b[2]:.2f} cm ({b[0]}/{b[1]} below s)")
    folders = [f for f in REMOVALS if f.startswith(f"removal-{scenario}-")]
    assert len(rows) - 3 == len(folders)
    for row in rows[3:]:
        (folder,) = [f for f in folders if _label(f.removeprefix(f"removal-{scenario}-"))
                     == row[0]]
        with (RESULTS / folder / "runs.csv").open(newline="") as handle:
            runs = list(csv.DictReader(handle))
        assert {int(r["seed"]) for r in runs} == set(range(50000, 50050))
        for shown, family in zip(row[1:], keep, strict=True):
            c, b = _removal_cell([r for r in runs if r["controller"] == family]), base[family]
            delta = "" if b is None else f", {c[2] - b[2]:+.2f}"
            assert shown == f"{c[2]:.2f} cm{delta} ({c[0]}/{c[1]} below s)", (folder, family)


def _kept_folder(scenario, suffix):
    """The round-three folder that keeps every cause (lane's Kalman point has its own)."""
    return f"round3-{scenario}-{suffix}" + ("-kalman" if (scenario, suffix) == ("lane", "sets")
                                           else "")


def _label(cause):
    """The row label of a cause: the page's wording (the numbers are re-derived here)."""
    return load_script(ROOT / "docs" / "round3_tables.py", "round3_tables").CAUSES[cause]


@pytest.mark.parametrize("folder", REMOVALS)
def test_each_removal_folder_is_its_scenario_file(folder):
    import tomllib

    path = ROOT / "docs" / "scenarios" / f"{folder}.toml"
    data = tomllib.loads(path.read_text("utf-8"))
    record = json.loads((RESULTS / folder / "campaign.json").read_text("utf-8"))
    for key, value in data.get("scenario", {}).items():  # false: None (no cap)
        assert record["parameters"][key] == (None if value is False else value), (folder, key)
    for key, value in data["simulation"].items():
        assert record["settings"][key] == value, (folder, key)
    assert "--runs 50 --seed 50000 --out docs/results/removal-SCENARIO-CAUSE" in VERDICTS


def test_the_goal_clauses_are_the_files():
    """Each clause of the goal re-derived: the ≤ 5 % points of the set curves and the
    baselines nearest the wall, containment, round two's runs, worst scenarios, gaps."""
    text = " ".join(VERDICTS.split("<!-- table round3-goals -->")[1]
                    .split("<!-- end round3-goals -->")[0].split())
    ops: dict[str, list[list[str]]] = {}
    for r in _table_rows(VERDICTS, "round3-operating-points")[2:]:
        ops.setdefault(r[0].strip("`"), []).append(r)
    for sc in ("landmark-bias", "adversarial", "lane"):
        sets = next(r for r in ops[sc] if r[1].startswith("sets-of-densities")
                    and "carried" not in r[1])
        base = next(r for r in ops[sc] if not r[1].startswith("sets-of-densities"))
        assert f"sets of densities ({sets[2]}) {sets[3]} at {sets[4]} cm" in text
        # not dominated: the set point is further from the wall than the baseline's
        assert float(sets[4]) > float(base[4])
        assert f"{base[3]} at {base[4]} cm: not dominated" in text
    one = COLUMNS["sets of densities (Kalman gain, κ 2.5)"]
    lowest = min(json.loads((RESULTS / f"round3-{sc}-{one[sc][0]}" / "sets-of-densities" /
                             "set_kappa=2.5,filter_gain=kalman" / "summary.json").read_text())
                 ["controllers"]["sets-of-densities"]["containment_rate"] for sc in SCENARIOS)
    assert lowest >= 0.999 and f"lowest {100 * lowest:.2f} %" in text
    for sc in ("paper", "switching", "drift"):
        with (RESULTS / f"blind2-{sc}" / "runs.csv").open(newline="") as handle:
            old = [r for r in csv.DictReader(handle) if r["controller"] == "sets-of-densities"]
        (new,) = [rows for p, rows in _points(f"round3-{sc}-sets")
                  if p["knobs"] == {"set_kappa": 2.5, "filter_gain": "kalman"}]
        for rows in (new, old):
            below = sum(int(r["violation_steps"]) > 0 for r in rows)
            assert f"{below}/{len(rows)} at {100 * _mean_distance(rows):.2f} cm" in text
    sets = {sc: _cell(sc, spec) for sc, spec in one.items()}
    margin = {sc: _cell(sc, spec) for sc, spec in COLUMNS["ekf-margin (κ 3.5)"].items()}
    for sc in SCENARIOS:
        if sets[sc] and margin[sc]:
            assert f"`{sc}` {100 * (sets[sc][4] - margin[sc][4]):+.2f} cm" in text
    assert "; not met." in text  # the gaps above exceed 1 cm on paper, drift, landmark-bias


def _gap_text(gaps):
    lo, hi = min(gaps), max(gaps)
    return f"{lo:.2f}" if f"{lo:.2f}" == f"{hi:.2f}" else f"{lo:.2f}–{hi:.2f}"


def test_the_readme_sentences_are_the_files():
    """The README's sentence per scenario and its goal paragraph, from the runs."""
    text = " ".join(README.split())
    c = {name: {sc: _cell(sc, col.get(sc)) for sc in SCENARIOS} for name, col in COLUMNS.items()}
    sets, margin, stage, tuned = (c[name] for name in COLUMNS)

    def nearer(sc, *others):
        return _gap_text([100 * (sets[sc][4] - o[sc][4]) for o in others])

    assert f"3.5σ margin are as safe, {nearer('paper', margin, stage)} cm nearer" in text
    assert f"(σ_b = 0.03 d_max) is as safe, {nearer('switching', tuned)} cm nearer" in text
    far = _gap_text([100 * (o["adversarial"][4] - sets["adversarial"][4])
                     for o in (margin, stage)])
    assert f"multi-stage and {far} cm nearer (intervals apart)" in text
    assert f"is as safe and {nearer('adversarial', tuned)} cm nearer than the sets" in text
    assert f"are as safe, {nearer('drift', margin, stage)} cm nearer" in text
    assert f"goes below `s` in {tuned['drift'][0]} of {tuned['drift'][1]} runs" in text
    assert f"every EKF is as safe, {nearer('landmark-bias', margin, stage, tuned)} cm" in text
    gaps = {sc: 100 * (sets[sc][4] - margin[sc][4]) for sc in SCENARIOS}
    far = [sc for sc in SCENARIOS if gaps[sc] > 1.0]
    near = [sc for sc in SCENARIOS if gaps[sc] <= 1.0]
    assert (f"({', '.join(f'{gaps[sc]:+.2f}' for sc in far)} cm on "
            f"{', '.join(f'`{sc}`' for sc in far)}; within it on "
            f"{' and '.join(f'`{sc}`' for sc in near)})") in text
    lane = _gap_text([100 * (sets["lane"][4] - o["lane"][4]) for o in (margin, tuned)])
    assert (f"go below it in {margin['lane'][0]} and {tuned['lane'][0]} of 200 runs, {lane} cm "
            "nearer the marking") in text and sets["lane"][0] == 0
    goals = " ".join(VERDICTS.split("<!-- table round3-goals -->")[1].split())
    for sc in ("landmark-bias", "adversarial", "lane"):
        line = goals.split(f"**`{sc}`, the ≤ 5 % point**")[1].split("* **")[0]
        shown = line.split("the set point is ")[1].split(" cm")[0]
        assert f"{shown} cm on `{sc}`" in text, sc
    rows = dict(removal_rows := [(r[0], r[1:]) for r in _table_rows(VERDICTS, "removals-paper")])
    bias = rows["the steering bias (its bound 0)"]
    own, ekf = (float(cell.split(", ")[1].split(" ")[0]) for cell in bias)
    assert removal_rows and f"comes {-own:.2f} cm nearer on `paper` (ekf-margin {-ekf:.2f} cm)" \
        in text



def test_the_rule_with_learned_constants_is_the_files():
    """The rule re-derived by the blind page's test's own implementation (``_chosen``)."""
    from .test_blind_docs import _chosen

    folders = ("frontier-paper", "frontier-switching", "tune3-adversarial", "tune3-drift",
               "tune3-landmark-bias")
    assert all((RESULTS / f / "frontier.json").exists() for f in folders)
    best = _chosen(folders)
    block = PAGE.split("<!-- table rule3 -->")[1].split("<!-- end rule3 -->")[0]
    rows = [[c.strip() for c in ln.strip("|").split("|")] for ln in block.strip().splitlines()
            if ln.startswith("|")][2:]
    shown = {r[0]: dict(kv.split("=") for kv in r[1].split(", ")) for r in rows}
    assert shown == {family: {k: str(v) for k, v in knobs.items()}
                     for family, (knobs, _, _) in best.items()}


def test_the_rule_sentence_is_the_files():
    def count(folder, kappa):
        (p,) = [p for p, _ in _points(folder)
                if p["knobs"] == {"set_kappa": kappa, "filter_gain": "kalman"}]
        return p["below_s"]["count"], 100 * p["mean_distance"]["value"]

    new, old = count("tune3-adversarial", 2.5), count("tune-adversarial", 2.5)
    text = " ".join(PAGE.split())
    assert (f"`set_kappa` 2.5 goes below `s` in {new[0]} of 200 tuning runs of `adversarial` "
            f"({old[0]} of 200 carried) at {new[1]:.2f} cm") in text
    assert count("tune3-drift", 2.5)[0] == count("tune3-landmark-bias", 2.5)[0] == 0


def _removal_delta(scenario, cause, family):
    """Mean distance [cm] with ``cause`` removed, less the same seeds with every cause."""
    with (RESULTS / f"removal-{scenario}-{cause}" / "runs.csv").open(newline="") as handle:
        gone = _removal_cell([r for r in csv.DictReader(handle) if r["controller"] == family])
    suffix, knobs = (("sets", {"set_kappa": 2.5, "filter_gain": "kalman"})
                     if family == "sets-of-densities" else ("baselines", {"margin_kappa": 3.5}))
    (rows,) = [[r for r in runs if int(r["seed"]) < 50050]
               for p, runs in _points(_kept_folder(scenario, suffix))
               if p["controller"] == family and p["knobs"] == knobs]
    kept = _removal_cell(rows)
    return gone, kept, gone[2] - kept[2]


def test_the_removal_prose_is_the_files():
    text = " ".join(VERDICTS.split("What the removals say")[1].split("On `lane`")[0].split())
    sets, ekf = "sets-of-densities", "ekf-margin"
    d = {(sc, c, f): _removal_delta(sc, c, f) for sc in ("paper", "switching", "landmark-bias")
         for c in ("bias0", "margin", "horizon1", "finer-u", "nocap") for f in (sets, ekf)}
    for f in (sets, ekf):
        d[("landmark-bias", "survey1mm", f)] = _removal_delta("landmark-bias", "survey1mm", f)
    bias = [-d[(sc, "bias0", sets)][2] for sc in ("paper", "switching", "landmark-bias")]
    assert ("nearer the wall on `paper`, {:.2f} cm on `switching` and {:.2f} cm on "
            "`landmark-bias`".format(*bias[1:])) in text and f"it brings the set controller " \
        f"{bias[0]:.2f} cm" in text
    ebias = [-d[(sc, "bias0", ekf)][2] for sc in ("paper", "switching", "landmark-bias")]
    assert "ekf-margin only {:.2f}, {:.2f} and {:.2f} cm".format(*ebias) in text
    for sc in ("paper", "switching"):
        own, other = d[(sc, "bias0", sets)][0][2], d[(sc, "bias0", ekf)][0][2]
        assert own < other and f"({own:.2f} against {other:.2f} cm)" in text
    survey = d[("landmark-bias", "survey1mm", sets)]
    esurvey = d[("landmark-bias", "survey1mm", ekf)]
    assert f"comes {-survey[2]:.2f} cm nearer (ekf-margin {-esurvey[2]:.2f} cm)" in text
    assert f"still keeps {survey[0][2] - esurvey[0][2]:.2f} cm more than ekf-margin" in text
    beyond = survey[1][2] - 5.0
    assert (f"they take {bias[2]:.2f} and {-survey[2]:.2f} cm of the {beyond:.2f} cm beyond"
            in text)
    margin = [-d[(sc, "margin", f)][2] for f in (sets, ekf)
              for sc in ("paper", "switching", "landmark-bias")]
    assert (f"costs the set controller {min(margin[:3]):.2f}–{max(margin[:3]):.2f} cm and "
            f"ekf-margin {min(margin[3:]):.2f}–{max(margin[3:]):.2f} cm") in text
    horizon = [d[(sc, "horizon1", f)][2] for sc in ("paper", "switching", "landmark-bias")
               for f in (sets, ekf)]
    assert min(horizon) > 0 and f"(+{min(horizon):.2f} to +{max(horizon):.2f} cm)" in text
    small = max(abs(d[(sc, c, f)][2]) for sc in ("paper", "switching", "landmark-bias")
                for c in ("finer-u", "nocap") for f in (sets, ekf))
    assert small < 0.06 and "(under 0.06 cm on each of the three, both families)" in text


def test_the_lane_removal_prose_is_the_files():
    text = " ".join(VERDICTS.split("On `lane` the set controller's")[1].split("\n## ")[0].split())
    sets, ekf = "sets-of-densities", "ekf-margin"
    d = {(c, f): _removal_delta("lane", c, f)
         for c in ("sensor1mm", "offset0", "margin", "horizon1", "finer-u", "nocap")
         for f in (sets, ekf)}
    kept = d[("margin", sets)][1][2]
    assert text.startswith(f"{kept:.2f} cm from the marking ({kept - 25:.2f} cm beyond")
    assert (f"comes {-d[('sensor1mm', sets)][2]:.2f} cm nearer, without the steering offset "
            f"{-d[('offset0', sets)][2]:.2f} cm (ekf-margin {-d[('sensor1mm', ekf)][2]:.2f} and "
            f"{-d[('offset0', ekf)][2]:.2f} cm)") in text
    assert (f"costs it {-d[('margin', sets)][2]:.2f} cm (ekf-margin {-d[('margin', ekf)][2]:.2f}"
            f" cm, and without it {d[('margin', ekf)][0][0]} of") in text
    h = d[("horizon1", sets)]
    assert f"brings it {-h[2]:.2f} cm nearer but puts {h[0][0]} of its 50 runs" in text
    assert f"the input step costs {-d[('finer-u', sets)][2]:.2f} cm" in text
    assert d[("nocap", sets)][2] == 0.0 and d[("nocap", ekf)][2] == 0.0
