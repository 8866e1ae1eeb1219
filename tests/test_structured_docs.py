"""``docs/structured.md`` says what its result files say: every table row is rendered
from the committed files (``docs/structured_tables.py``), the prose numbers recomputed
here from the same files."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from . import page_numbers as pn
from .scripts import load_script

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGE = (ROOT / "docs" / "structured.md").read_text(encoding="utf-8")
TEXT = " ".join(PAGE.split())


@pytest.fixture(scope="module")
def tables():
    return load_script(ROOT / "docs" / "structured_tables.py", "structured_tables")


def _summary(folder):
    return json.loads((RESULTS / folder / "summary.json").read_text(encoding="utf-8"))


def test_every_table_of_the_page_is_rendered_from_its_files(tables):
    rendered = tables.tables()
    assert set(rendered) >= {"filter only", "speed", "campaign landmark-bias"}
    for name, table in rendered.items():
        for line in table.splitlines():
            assert line in PAGE, f"docs/structured.md lacks the row {line!r} of {name}"
    for pair in tables.PAIRS.values():
        for _, folder in pair:
            if (RESULTS / folder).exists():
                assert f"--out docs/results/{folder}`" in PAGE


def test_landmark_bias_sentences_match_the_campaigns():
    after = _summary("campaign-landmark-bias-carried")["controllers"]
    before = _summary("campaign-landmark-bias-per-update")["controllers"]
    s, b, m = after["sets-of-densities"], before["sets-of-densities"], after["ekf-margin"]
    assert b["estimates_lost"] == b["runs"] == 200 and s["estimates_lost"] == 0
    assert (f"halted {b['estimates_lost']} of {b['runs']} runs with the per-update model and "
            f"halts {s['estimates_lost']} of {s['runs']}") in TEXT
    assert (f"goes below `s` in {s['runs_with_violation']} of {s['runs']} runs at a mean "
            f"distance of {100 * s['mean_distance']:.2f} cm") in TEXT
    assert (f"ekf-margin goes below `s` in {m['runs_with_violation']} runs at "
            f"{100 * m['mean_distance']:.2f} cm") in TEXT
    assert (f"own 3σ set on {100 * m['containment_rate']:.1f} % of the steps") in TEXT
    gap = 100 * (s["mean_distance"] - m["mean_distance"])
    assert f"{gap:.1f} cm further from the wall than ekf-margin on average" in TEXT


def test_readme_sentence_matches_the_landmark_bias_campaign():
    readme = " ".join((ROOT / "docs" / "verdicts.md").read_text(encoding="utf-8").split())
    s = _summary("campaign-landmark-bias-carried")["controllers"]["sets-of-densities"]
    assert s["estimates_lost"] == 0
    assert ("carried as `Constant` parameters ([structured mean sets](structured.md)) "
            "none halts") in readme


def test_filter_only_sentences_match_the_study():
    record = json.loads((RESULTS / "structured-filter-only.json").read_text(encoding="utf-8"))
    s = record["filters"]["structured"]["summary"]
    e = record["filters"]["ellipsoidal"]["summary"]
    assert s["lost"] == 0 and e["lost"] == e["runs"]
    assert (f"the ellipsoidal filter loses its estimate in all {e['runs']} runs, between "
            f"steps {e['lost_steps'][0]} and {e['lost_steps'][1]}") in TEXT
    parts = record["filters"]["structured"]["runs"][0]["widths"]["300"]
    head = parts["heading_parts_deg"]
    assert (f"of its {parts['heading_deg']:.1f}° heading half-width at step 300 "
            f"(seed 0), the three constant offsets account for "
            f"{head['constant offsets']:.1f}° and the per-step terms for "
            f"{head['step terms']:.1f}°") in TEXT
    mapped = record["long-mapped"]
    beyond = record["long"]
    assert f"{mapped['lost']} of {len(mapped['runs'])} 3,000-step runs" in TEXT
    assert (f"loses it in all {len(beyond['runs'])} runs, at steps "
            f"{min(beyond['lost_steps'])}–{max(beyond['lost_steps'])}") in TEXT


def test_speed_sentence_matches_the_benchmark():
    record = json.loads((ROOT / "benchmarks" / "results" / "structured.json")
                        .read_text(encoding="utf-8"))
    c = record["cases"]
    assert f"prediction costs {c['predict']['ratio']:.2f}× the ellipsoid's" in TEXT
    camp = _summary("campaign-landmark-bias-carried")["controllers"]
    sets, margin = (1e3 * camp[k]["mean_plan_seconds"] for k in ("sets-of-densities", "ekf-margin"))
    assert f"plans in {sets:.2f} ms per step on average, ekf-margin in {margin:.2f} ms" in TEXT
    over = [k for k, v in c.items() if v["ratio"] > 2.0]
    assert over == ["predict"] or not over


def test_adversarial_sentences_match_the_campaigns():
    a = _summary("campaign-adversarial-carried")["controllers"]
    b = _summary("campaign-adversarial-per-step")["controllers"]
    s, p, m = a["sets-of-densities"], b["sets-of-densities"], a["ekf-margin"]
    assert (f"it goes below `s` in {s['runs_with_violation']} of {s['runs']} runs at "
            f"{100 * s['mean_distance']:.2f} cm, with the per-step model in "
            f"{p['runs_with_violation']} at {100 * p['mean_distance']:.2f} cm, and ekf-margin in "
            f"{m['runs_with_violation']} at {100 * m['mean_distance']:.2f} cm") in TEXT
    assert (f"on {100 * s['containment_rate']:.1f} % of the steps (per-step: "
            f"{100 * p['containment_rate']:.1f} %)") in TEXT


def test_drift_sentences_match_the_campaigns():
    a = _summary("campaign-drift")["controllers"]
    b = _summary("campaign-drift-per-step")["controllers"]
    s, p, m = a["sets-of-densities"], b["sets-of-densities"], a["ekf-margin"]
    assert (f"the set controller goes below `s` in {s['runs_with_violation']} of {s['runs']} runs "
            f"at {100 * s['mean_distance']:.2f} cm; with the per-step model in "
            f"{p['runs_with_violation']} at {100 * p['mean_distance']:.2f} cm. ekf-margin goes "
            f"below in {m['runs_with_violation']} at {100 * m['mean_distance']:.2f} cm") in TEXT
    assert (f"on {100 * s['containment_rate']:.2f} % of the steps, ekf-margin's on "
            f"{100 * m['containment_rate']:.1f} %") in TEXT


# -- the tables' numbers re-derived here from the raw files with csv and numpy
# (tests/page_numbers.py), not through docs/structured_tables.py

def test_the_filter_only_table_is_what_the_runs_give():
    record = json.loads((RESULTS / "structured-filter-only.json").read_text(encoding="utf-8"))
    rows = pn.table(pn.block(PAGE, "filter only"))
    assert [r["filter"] for r in rows] == ["structured", "ellipsoidal"]
    for row in rows:
        runs = record["filters"][row["filter"]]["runs"]
        lost = [r["lost_step"] for r in runs if r["lost_step"] >= 0]
        assert pn.same(row["runs"], len(runs)) and pn.same(row["estimate lost"], len(lost))
        assert row["lost at step"] == (f"{min(lost)}–{max(lost)}" if lost else "–")
        widths = row["heading half-width at 100 / 200 / 300 [°, median]"].split(" / ")
        for step, cell in zip(("100", "200", "300"), widths, strict=True):
            alive = [r["widths"][step]["heading_deg"] for r in runs
                     if step in r["widths"] and not 0 <= r["lost_step"] <= int(step)]
            if cell == "lost":
                assert len(alive) < len(runs) / 2, (row["filter"], step)
            else:
                assert pn.same(cell, float(np.median(alive))), (row["filter"], step)
        assert pn.same(row["truth in 3σ set (worst run)"],
                       100 * min(r["containment"] for r in runs))


CAMPAIGN_TABLES = ("landmark-bias", "adversarial", "drift")


@pytest.mark.parametrize("scenario", CAMPAIGN_TABLES)
def test_the_campaign_tables_are_what_the_runs_give(scenario):
    rows = pn.table(pn.block(PAGE, f"campaign {scenario}"))
    assert len(rows) == {"drift": 4}.get(scenario, 5)
    for row in rows:
        runs = [r for r in pn.runs(RESULTS / row["campaign"] / "runs.csv")
                if r["controller"] == row["controller"]]
        c = pn.counted(runs)
        assert pn.same(row["runs"], c["runs"]) and c["runs"] == 200
        assert pn.same(row["runs below s [%]"], *c["below_s"][1:]), row
        assert pn.same(row["crashes"], c["crash"][0]), row
        assert pn.same(row["halted"], c["estimates_lost"]), row
        assert pn.mean_interval_ok(row["mean distance [cm]"], *c["mean_distance"]), row
        assert pn.same(row["truth in own 3σ set"], 100 * c["containment"][0]), row


def test_the_speed_table_is_what_the_benchmark_gives():
    cases = json.loads((ROOT / "benchmarks" / "results" / "structured.json")
                       .read_text(encoding="utf-8"))["cases"]
    rows = pn.table(pn.block(PAGE, "speed"))
    assert [r["call"] for r in rows] == list(cases)
    for row in rows:
        case = cases[row["call"]]
        assert pn.same(row["structured [ms]"], case["structured_ms"])
        assert pn.same(row["ellipsoid [ms]"], case["ellipsoid_ms"])
        assert pn.same(row["structured / ellipsoid"],
                       case["structured_ms"] / case["ellipsoid_ms"])


def test_learned_adversarial_sentences_match_the_campaigns():
    learned = _summary("campaign-adversarial")["controllers"]["sets-of-densities"]
    carried = _summary("campaign-adversarial-carried")["controllers"]["sets-of-densities"]
    margin = _summary("campaign-adversarial")["controllers"]["ekf-margin"]
    assert (f"moves the same point to {learned['runs_with_violation']} of {learned['runs']} "
            f"runs below `s` at {100 * learned['mean_distance']:.2f} cm (the truth inside its "
            f"own 3σ set on {100 * learned['containment_rate']:.1f} % of the steps)") in TEXT
    assert learned["runs_with_violation"] < carried["runs_with_violation"]
    gap = 100 * (learned["mean_distance"] - carried["mean_distance"])
    assert f"for {gap:.2f} cm of distance" in TEXT
    assert f"still far from ekf-margin's {margin['runs_with_violation']}" in TEXT
    study = json.loads((RESULTS / "learned-adversarial.json").read_text(encoding="utf-8"))
    assert f"{study['summary']['bias_set_over_bound_median']:.2f} of its bound" in TEXT
    plans = (1e3 * learned["mean_plan_seconds"], 1e3 * carried["mean_plan_seconds"])
    assert f"plans in {plans[0]:.2f} ms per step on average here against {plans[1]:.2f} ms" in TEXT


def test_error_state_plan_sentence_matches_the_benchmark():
    record = json.loads((ROOT / "benchmarks" / "results" / "error_state_plan.json")
                        .read_text(encoding="utf-8"))
    n3, n5 = record["cases"]["N=3"], record["cases"]["N=5"]
    assert (f"one plan takes {n3['error_states_ms']:.2f} ms at N = 3 and "
            f"{n5['error_states_ms']:.2f} ms at N = 5") in TEXT
    assert (f"against {n3['per_step_ms']:.2f} and {n5['per_step_ms']:.2f} ms for the paper's "
            f"planner") in TEXT
    assert (f"({n3['error states / per step']:.2f}× and {n5['error states / per step']:.2f}×, "
            "within the 2× target)") in TEXT
    assert all(c["error states / per step"] <= 2.0 for c in record["cases"].values())
    assert f"at a load of {record['load_average']:.1f} on 2 cores" in TEXT


def test_learned_constants_sentences_match_their_files():
    cov = json.loads((RESULTS / "learned-coverage.json").read_text(encoding="utf-8"))
    n, b = cov["nominal"], cov["bounded"]
    assert (f"the true constant is inside the learned set in {100 * n['inside_last_step']:.2f} % "
            f"of {n['runs']:,} runs (binomial σ {100 * n['binomial_sd']:.1f} %") in TEXT
    assert (f"inside at every step in {100 * b['inside_every_step']:.2f} % of {b['runs']:,} runs, "
            f"at a learned half-width of {b['median_learned_over_prior_width']:.2f}") in TEXT
    adv = json.loads((RESULTS / "learned-adversarial.json").read_text(encoding="utf-8"))["summary"]
    assert (f"from y {adv['carried_y_cm_300_median']:.2f} to "
            f"{adv['learned_y_cm_300_median']:.2f} cm and heading "
            f"{adv['carried_heading_deg_300_median']:.2f}° to "
            f"{adv['learned_heading_deg_300_median']:.2f}°") in TEXT
    runs = len(json.loads((RESULTS / "learned-adversarial.json").read_text())["runs"])
    assert (f"in {adv['bias_inside_every_step']} of {runs} runs and no estimate lost" in TEXT
            and adv["learned_lost"] == 0)
    lb = json.loads((RESULTS / "learned-filter-only.json").read_text(encoding="utf-8"))
    learned, carried = lb["filters"]["learned"]["summary"], lb["filters"]["preset"]["summary"]
    assert (f"y {learned['y_cm_300']['median']:.2f} cm and heading "
            f"{learned['heading_deg_300']['median']:.1f}° (medians of {learned['runs']} "
            "seeds)") in TEXT
    assert abs(learned["y_cm_300"]["median"] - carried["y_cm_300"]["median"]) < 1e-6
    assert learned["lost"] == 0 and learned["offsets_inside_every_step"] == learned["runs"]
    assert f"the learned set {learned['oracle_ratio']['median']:.2f}× the Gaussian batch" in TEXT
    ideal = learned["ideal_y_cm_median"]
    assert (f"would be {ideal['0']:.2f} cm, with all but the weakest" in TEXT
            and f"still {ideal['1']:.2f} cm" in TEXT)


def test_learned_landmark_bias_changes_no_run():
    def rows(folder):
        with (RESULTS / folder / "runs.csv").open(encoding="utf-8") as handle:
            # every metric; not the campaign's id, the planning time or goal_step (a
            # column the older file does not have; this scenario has no goal)
            return {r["seed"]: {k: v for k, v in r.items()
                                if "seconds" not in k and k not in ("campaign", "goal_step")}
                    for r in csv.DictReader(handle) if r["controller"] == "sets-of-densities"}

    learned, carried = rows("campaign-landmark-bias"), rows("campaign-landmark-bias-carried")
    assert len(learned) == 200 and learned == carried
    assert "all 200 of the set controller's rows" in TEXT
    plans = [1e3 * _summary(f)["controllers"]["sets-of-densities"]["mean_plan_seconds"]
             for f in ("campaign-landmark-bias", "campaign-landmark-bias-carried")]
    assert f"It plans in {plans[0]:.2f} ms per step against {plans[1]:.2f} ms carried" in TEXT
