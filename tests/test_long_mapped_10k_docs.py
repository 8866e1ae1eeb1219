"""The 10,000-step runs of ``docs/long_runs.md`` against their runs files.

Every row of the ``long-mapped-10k`` table is recomputed here from the ``runs.csv``
of its folder (counts, the median step of a halt, the mean over runs of the run's mean
distance, the lowest run's containment), and the prose's numbers from the same rows;
each folder was made from the scenario file its documented command names.
"""

import csv
import json
import statistics
from pathlib import Path

import pytest
import tomllib

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "results"
PAGE = (ROOT / "docs" / "long_runs.md").read_text(encoding="utf-8")
TOML = ROOT / "docs" / "scenarios" / "long-mapped-10k.toml"

#: (controller, configuration as the table names it, runs file under docs/results)
POINTS = [
    ("sets-of-densities", "Kalman gain, set_kappa 2.5 (the one configuration)",
     "campaign-long-mapped-10k/runs.csv"),
    ("sets-of-densities", "combined gain, set_kappa 2",
     "frontier-long-mapped-10k-combined/sets-of-densities/"
     "set_kappa=2.0,filter_gain=combined/runs.csv"),
    ("sets-of-densities", "combined gain, set_kappa 3",
     "frontier-long-mapped-10k-combined/sets-of-densities/"
     "set_kappa=3.0,filter_gain=combined/runs.csv"),
    ("sets-of-densities", "combined gain, filter_gain_weight 0.1, set_kappa 2.5",
     "frontier-long-mapped-10k-lam01/sets-of-densities/"
     "set_kappa=2.5,filter_gain=combined,filter_gain_weight=0.1/runs.csv"),
    ("sets-of-densities", "combined gain, filter_gain_weight 0.1, set_kappa 3",
     "frontier-long-mapped-10k-lam01/sets-of-densities/"
     "set_kappa=3.0,filter_gain=combined,filter_gain_weight=0.1/runs.csv"),
    ("ekf-margin", "margin_kappa 3.5 (the one configuration)",
     "campaign-long-mapped-10k/runs.csv"),
]


def _runs(controller, path):
    with (RESULTS / path).open(newline="", encoding="utf-8") as handle:
        return [r for r in csv.DictReader(handle) if r["controller"] == controller]


def _table():
    block = PAGE.split("<!-- table long-mapped-10k -->")[1].split("<!-- end long-mapped-10k")[0]
    return [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in block.strip().splitlines() if line.strip().startswith("|")][2:]


def _lost(runs):
    return [int(r["estimate_lost_step"]) for r in runs if int(r["estimate_lost_step"]) >= 0]


def test_every_row_is_its_runs_file():
    rows = _table()
    assert [r[:2] for r in rows] == [[c, conf] for c, conf, _ in POINTS]
    for row, (controller, _, path) in zip(rows, POINTS, strict=True):
        runs = _runs(controller, path)
        assert {int(r["seed"]) for r in runs} == set(range(60000, 60020))
        lost = _lost(runs)
        # a run that did not halt ran all its steps
        assert all(int(r["steps"]) == 10_000 for r in runs if int(r["estimate_lost_step"]) < 0)
        mean = 100 * sum(float(r["mean_distance [m]"]) for r in runs) / len(runs)
        expected = [str(len(runs)), str(sum(r["crash"] == "True" for r in runs)),
                    str(len(lost)), f"{statistics.median(lost):g}" if lost else "—",
                    str(sum(int(r["violation_steps"]) > 0 for r in runs)),
                    str(sum(int(r["violation_steps"]) for r in runs)), f"{mean:.2f}",
                    f"{100 * min(float(r['containment_rate [fraction]']) for r in runs):.2f} %"]
        assert row[2:] == expected, path


def test_the_prose_is_the_files():
    text = " ".join(PAGE.split("<!-- end long-mapped-10k -->")[1].split("## Reproducing")[0]
                    .split())
    one = _runs("sets-of-densities", POINTS[0][2])
    lost = _lost(one)
    assert len(lost) == len(one) == 20 and "in every one of the 20 runs" in text
    assert (f"median step of {statistics.median(lost):g} (the first at step {min(lost)}), "
            "never having gone below `s`") in text
    assert all(int(r["violation_steps"]) == 0 for r in one)
    k2, k3, lam, lam3, ekf = (_runs(c, p) for c, _, p in POINTS[1:])
    mean3 = 100 * sum(float(r["mean_distance [m]"]) for r in lam3) / len(lam3)
    assert all(int(r["violation_steps"]) == 0 for r in lam3) and not _lost(lam3)
    assert f"at `set_kappa` 3 with none below `s` at {mean3:.2f} cm" in text
    assert all(int(r["violation_steps"]) > 0 for r in k2) and "goes below `s` in every run" in text
    assert f"at 3 in {sum(int(r['violation_steps']) > 0 for r in k3)} of 20" in text
    assert (f"ekf-margin runs to the end with {sum(int(r['violation_steps']) > 0 for r in ekf)} "
            f"of 20 runs below `s` ({sum(int(r['violation_steps']) for r in ekf)} steps)") in text
    assert (f"with {sum(int(r['violation_steps']) > 0 for r in lam)} of 20 runs below `s` "
            f"({sum(int(r['violation_steps']) for r in lam)} steps)") in text
    for runs in (k2, k3, lam, lam3, ekf):
        assert not _lost(runs) and all(int(r["steps"]) == 10_000 for r in runs)


@pytest.mark.parametrize("folder", ["campaign-long-mapped-10k",
                                    "frontier-long-mapped-10k-combined",
                                    "frontier-long-mapped-10k-lam01"])
def test_each_folder_is_the_scenario_file(folder):
    data = tomllib.loads(TOML.read_text("utf-8"))
    campaigns = ([RESULTS / folder / "campaign.json"] if folder.startswith("campaign")
                 else sorted((RESULTS / folder).glob("*/*/campaign.json")))
    assert campaigns
    for path in campaigns:
        record = json.loads(path.read_text("utf-8"))
        assert [list(p) for p in record["parameters"]["landmarks"]] == data["scenario"][
            "landmarks"]
        assert record["settings"]["steps"] == data["simulation"]["steps"] == 10_000
    assert f"--out docs/results/{folder}" in PAGE


def test_the_readme_sentence_is_the_files():
    readme = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    one = _runs("sets-of-densities", POINTS[0][2])
    lam, ekf = _runs(*POINTS[4][::2]), _runs(*POINTS[5][::2])
    mean3 = 100 * sum(float(r["mean_distance [m]"]) for r in lam) / len(lam)
    lost = _lost(one)
    assert (f"halts, never below `s`, in {len(lost)} of {len(one)} runs (median step "
            f"{statistics.median(lost):g})") in readme
    assert all(int(r["violation_steps"]) == 0 for r in one)
    assert (f"runs all 10,000 steps with {sum(int(r['violation_steps']) > 0 for r in lam)} of 20 "
            f"runs below `s` at {mean3:.2f} cm, ekf-margin with "
            f"{sum(int(r['violation_steps']) > 0 for r in ekf)}") in readme
    assert not _lost(lam) and "`filter_gain_weight` 0.1 and `set_kappa` 3 runs all" in readme


def _point_runs(folder, controller, knobs):
    """The runs of one frontier point, read from its own ``runs.csv``."""
    record = json.loads((RESULTS / folder / "frontier.json").read_text("utf-8"))
    (point,) = [p for p in record["points"]
                if p["controller"] == controller and p["knobs"] == knobs]
    with (RESULTS / folder / point["folder"] / "runs.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


def _cell(runs):
    below = sum(int(r["violation_steps"]) > 0 for r in runs)
    mean = 100 * sum(float(r["mean_distance [m]"]) for r in runs) / len(runs)
    return below, len(runs), mean


LAM = {"set_kappa": 2.5, "filter_gain": "combined", "filter_gain_weight": 0.1}
LAM3 = {**LAM, "set_kappa": 3.0}
ONE = {"set_kappa": 2.5, "filter_gain": "kalman"}
#: scenario -> the rule's folder of the one configuration, and of ekf-margin (κ 3.5)
TUNING = {"paper": ("frontier-paper", "frontier-paper"),
          "switching": ("frontier-switching", "frontier-switching"),
          "adversarial": ("tune3-adversarial", "tune-adversarial"),
          "drift": ("tune3-drift", "tune-drift"),
          "landmark-bias": ("tune3-landmark-bias", "tune-landmark-bias")}


def test_the_tuning_seed_table_is_the_runs_files():
    block = PAGE.split("<!-- table tune-lam01 -->")[1].split("<!-- end tune-lam01")[0]
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in block.strip().splitlines() if line.strip().startswith("|")][2:]
    assert [r[0] for r in rows] == [f"`{sc}`" for sc in TUNING]
    cells, halted = {}, 0
    for row, (sc, (sets, ekf)) in zip(rows, TUNING.items(), strict=True):
        points = [_point_runs(f"tune-lam01-{sc}", "sets-of-densities", LAM),
                  _point_runs(f"tune-lam01-{sc}", "sets-of-densities", LAM3),
                  _point_runs(sets, "sets-of-densities", ONE),
                  _point_runs(ekf, "ekf-margin", {"margin_kappa": 3.5})]
        assert all({int(r["seed"]) for r in runs} == set(range(20000, 20200)) for runs in points)
        halted += sum(int(r["estimate_lost_step"]) >= 0 for r in points[1])
        got = [_cell(runs) for runs in points]
        assert row[1:] == [f"{b}/{n} at {m:.2f} cm" for b, n, m in got], sc
        cells[sc] = got
    text = " ".join(PAGE.split("<!-- end tune-lam01 -->")[1].split("## Reproducing")[0].split())
    assert all(lam[2] < one[2] for lam, _, one, _ in cells.values())   # nearer everywhere
    lam, _, _, ekf = cells["switching"]
    assert lam[0] == 0 and (f"keeps every run above `s` at {lam[2]:.2f} cm, where ekf-margin "
                            f"is at {ekf[2]:.2f} cm") in text
    adv = cells["adversarial"][0]
    assert adv[0] / adv[1] > 0.05 and f"below `s` in {adv[0]} of 200 `adversarial`" in text
    # κ 3: the rule's constraints on every frontier, and its cost against the one configuration
    three = [c[1] for c in cells.values()]
    assert all(b / n <= 0.05 for b, n, _ in three) and halted == 0
    counts = [str(b) for b, _, _ in three]
    assert f"({', '.join(counts[:-1])} and {counts[-1]} of 200 runs below `s`)" in text
    gains = [one[2] - c3[2] for _, c3, one, _ in cells.values()]
    assert min(gains) > 0 and f"(by {min(gains):.2f} to {max(gains):.2f} cm)" in text
    worst3, worst1 = max(c[1][2] for c in cells.values()), max(c[2][2] for c in cells.values())
    assert worst3 < worst1 and f"here {worst3:.2f} cm against {worst1:.2f} cm" in text
    assert (f"({cells['adversarial'][1][0]} against {cells['adversarial'][2][0]} of 200 on "
            "`adversarial`)") in text


def test_the_held_out_table_is_the_runs_files():
    block = PAGE.split("<!-- table heldout-lam01 -->")[1].split("<!-- end heldout-lam01")[0]
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in block.strip().splitlines() if line.strip().startswith("|")][2:]
    scenarios = ["paper", "switching", "adversarial", "drift", "landmark-bias", "lane"]
    assert [r[0] for r in rows] == [f"`{sc}`" for sc in scenarios]
    cells = {}
    for row, sc in zip(rows, scenarios, strict=True):
        one = "round3-lane-sets-kalman" if sc == "lane" else f"round3-{sc}-sets"
        points = [_point_runs(f"heldout-lam01-{sc}", "sets-of-densities", LAM3),
                  _point_runs(one, "sets-of-densities", ONE),
                  _point_runs(f"round3-{sc}-baselines", "ekf-margin", {"margin_kappa": 3.5})]
        assert all({int(r["seed"]) for r in runs} == set(range(50000, 50200)) for runs in points)
        got = [_cell(runs) for runs in points]
        assert row[1:] == [f"{b}/{n} at {m:.2f} cm" for b, n, m in got], sc
        cells[sc] = got
    text = " ".join(PAGE.split("<!-- end heldout-lam01 -->")[1].split("## Reproducing")[0]
                    .split())
    gains = [one[2] - cand[2] for cand, one, _ in cells.values()]
    assert min(gains) > 0 and f"(by {min(gains):.2f} to {max(gains):.2f} cm)" in text
    worse = [sc for sc, (cand, one, _) in cells.items() if cand[0] > one[0]]
    assert worse == ["paper"] and (f"on `paper` {cells['paper'][0][0]} against "
                                   f"{cells['paper'][1][0]} of 200 runs below `s`") in text
    for sc in ("switching", "adversarial"):
        cand, _, ekf = cells[sc]
        assert cand[2] < ekf[2] and cand[0] == ekf[0], sc
