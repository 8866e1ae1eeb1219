"""``docs/fresh.md``: the fresh-seed frontiers are what their runs give, ran the sweeps their
documented commands name, and every generated block of the page and the README line is
rendered from them (``docs/fresh.py``)."""

import functools
import json
import re
from pathlib import Path

import numpy as np
import pytest

from solvers.experiments._frontier import frontier_record
from solvers.experiments._sweep import SweepPoint, load_sweep, sweep_points

from . import page_numbers as pn
from .scripts import load_script

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGE = (ROOT / "docs" / "fresh.md").read_text(encoding="utf-8")
#: The README's verdict before round three, moved to the verdicts page.
README = (ROOT / "docs" / "verdicts.md").read_text(encoding="utf-8")
#: folder -> the sweep file its documented command names
FOLDERS = {"fresh-landmark-bias": "sweep-fresh-landmark-bias.toml",
           "fresh-adversarial": "sweep-fresh-adversarial.toml",
           "fresh-drift": "sweep-fresh-drift.toml",
           "fresh-adversarial-walk001": "sweep-near-constant-ekf.toml",
           "fresh-drift-walk001": "sweep-near-constant-ekf.toml",
           "fresh-paper": "sweep-fresh-nominal.toml",
           "fresh-switching": "sweep-fresh-nominal.toml",
           "fresh-switching-walk003": "sweep-fresh-tuned-walk.toml"}


@pytest.fixture(scope="module")
def fresh():
    return load_script(ROOT / "docs" / "fresh.py", "fresh")


@pytest.mark.parametrize("folder", FOLDERS)
def test_each_frontier_is_what_its_runs_give(folder):
    record = json.loads((RESULTS / folder / "frontier.json").read_text(encoding="utf-8"))
    assert (record["runs"], record["seed"]) == (200, 40000)
    points = [SweepPoint(p["controller"], tuple(p["knobs"].items())) for p in record["points"]]
    sweep = load_sweep(ROOT / "docs" / "scenarios" / FOLDERS[folder])
    assert [p.slug for p in points] == [p.slug for p in sweep_points(sweep)]
    again = frontier_record(record["scenario"], record["runs"], record["seed"],
                            [(p, RESULTS / folder / p.slug) for p in points],
                            record["safety_distance"])
    assert again == record
    assert (RESULTS / folder / "frontier.png").exists()
    assert (f"--sweep docs/scenarios/{FOLDERS[folder]} --runs 200 --seed 40000 "
            f"--out docs/results/{folder} --workers 2") in PAGE


def test_the_page_holds_every_block_rendered_from_the_files(fresh):
    for name, body in fresh.blocks().items():
        assert f"<!-- table {name} -->\n{body}\n<!-- end {name} -->" in PAGE, name
    assert fresh.readme_sentence() in README
    # the README's figure is the one --write draws from every fresh frontier
    assert "(figures/fresh-all.png)" in README and fresh.PANELS.exists()


def test_the_goal_check_reads_the_comparisons(fresh):
    for scenario in fresh.SCENARIOS:
        for row in fresh.goal_rows(scenario):
            if row["point"] is None:
                assert not row["met"]
                continue
            # the operating point is the curve's least conservative point at <= 5 % below s
            same = [p for p in fresh.record(scenario)["points"] if p["curve"] == row["curve"]
                    and p["below_s"]["value"] <= 0.05 and p["estimates_lost"] <= 10]
            assert row["point"]["mean_distance"]["value"] == min(
                p["mean_distance"]["value"] for p in same)
            assert row["met"] == (row["containment"] >= 0.999 and all(
                v in ("safer", "safer, nearer the wall") for v in row["verdicts"].values()))
            # a "nearer the wall" verdict: the point is nearer than every baseline point
            # and its interval lies below the nearest one's
            rec = fresh.record(scenario)
            for base, v in row["verdicts"].items():
                pts = [p for p in rec["points"] if p["curve"] == base]
                nearest = min(pts, key=lambda p: p["mean_distance"]["value"])
                if v == "safer, nearer the wall":
                    assert (row["point"]["mean_distance"]["value"]
                            < nearest["mean_distance"]["value"])
                    assert row["point"]["below_s"]["high"] < nearest["below_s"]["low"]


def test_the_words_match_the_goal_table(fresh):
    text = " ".join(PAGE.split())
    rows = {(sc, r["curve"]): r for sc in fresh.SCENARIOS for r in fresh.goal_rows(sc)}
    land = rows[("landmark-bias", "sets-of-densities (filter_gain=combined)")]
    gaps = [g for g in land["distance_gap"].values() if g is not None]
    assert f"it keeps {min(gaps):.2f} to {max(gaps):.2f} cm more from the wall" in text
    assert land["verdicts"]["ekf-margin"] == "less safe" and not land["met"]
    kalman = rows[("adversarial", "sets-of-densities (filter_gain=kalman)")]
    assert kalman["verdicts"]["ekf-margin"] == kalman["verdicts"]["multi-stage"] == \
        "safer, nearer the wall"
    assert kalman["verdicts"][fresh.NEAR_CONSTANT] == "overlap"
    assert kalman["containment"] < 0.999 and not kalman["met"]
    drift = rows[("drift", "sets-of-densities (filter_gain=combined)")]
    assert drift["verdicts"]["ekf-margin"] == drift["verdicts"]["multi-stage"] == "overlap"
    assert drift["verdicts"][fresh.NEAR_CONSTANT] == "safer"
    assert drift["containment"] >= 0.999
    assert all(g < 0 for b, g in drift["distance_gap"].items() if g is not None)
    assert fresh.operating_points(fresh.record("drift"))[fresh.NEAR_CONSTANT] is None
    assert not any(r["met"] for r in rows.values())
    assert "**lost**" in text and "**a tie**" in text


def test_no_worse_reads_the_tuning_frontier(fresh):
    """Each fresh set point is set beside the tuning point with its knobs, and its verdict
    against the tuning curve is re-derived here with numpy's own interpolation."""
    for scenario in fresh.NOMINAL:
        tuning = json.loads((RESULTS / f"frontier-{scenario}" / "frontier.json")
                            .read_text(encoding="utf-8"))
        rows = fresh.nominal_rows(scenario)
        assert {r["curve"] for r in rows} == set(fresh.SET_CURVES)
        for row in rows:
            old = sorted((p for p in tuning["points"] if p["curve"] == row["curve"]),
                         key=lambda p: p["mean_distance"]["value"])
            d = np.array([p["mean_distance"]["value"] for p in old])
            for q in row["points"]:
                p, same = q["point"], q["same"]
                assert same is not None and same["knobs"] == p["knobs"]
                assert any(t["knobs"] == same["knobs"] and t["curve"] == row["curve"]
                           and t["below_s"] == same["below_s"]
                           and t["mean_distance"] == same["mean_distance"]
                           for t in tuning["points"])
                x = p["mean_distance"]["value"]
                if not d[0] <= x <= d[-1]:
                    assert q["verdict"] is None
                    continue
                lo = np.interp(x, d, [o["below_s"]["low"] for o in old])
                hi = np.interp(x, d, [o["below_s"]["high"] for o in old])
                want = ("safer" if p["below_s"]["high"] < lo else
                        "less safe" if p["below_s"]["low"] > hi else "overlap")
                assert q["verdict"] == want, (scenario, p["knobs"])
            assert row["no_worse"] == all(q["verdict"] != "less safe" for q in row["points"])


def test_the_nominal_words_match_the_files(fresh):
    text = " ".join(PAGE.split())
    shift = max(abs(q["point"]["mean_distance"]["value"] - q["same"]["mean_distance"]["value"])
                for sc in fresh.NOMINAL for r in fresh.nominal_rows(sc) for q in r["points"])
    assert f"move by at most {100 * shift:.2f} cm" in text
    for sc in fresh.NOMINAL:
        for r in fresh.nominal_rows(sc):
            assert r["no_worse"]
            for q in r["points"]:             # "the intervals of the same knob overlap"
                a, b = q["point"]["below_s"], q["same"]["below_s"]
                assert a["low"] <= b["high"] and b["low"] <= a["high"]
    combined = "sets-of-densities (filter_gain=combined)"
    paper = fresh.operating_points(fresh.record("paper"))
    op = paper[combined]
    assert (op["knobs"]["set_kappa"], f"{100 * op['below_s']['value']:.1f}") == (2.5, "3.5")
    assert f"3.5 % of runs below `s` at {100 * op['mean_distance']['value']:.2f} cm" in text
    assert {fresh.verdict(fresh.record("paper"), op, b) for b in ("ekf-margin", "multi-stage")} \
        == {"overlap"}
    gaps = [100 * (op["mean_distance"]["value"] - paper[b]["mean_distance"]["value"])
            for b in ("ekf-margin", "multi-stage")]
    assert f"lie {min(gaps):.2f}–{max(gaps):.2f} cm nearer the wall" in text
    rec = fresh.record("switching")
    sw = fresh.operating_points(rec)
    op = sw[combined]
    walk = [sw[b] for b in fresh.TUNED_WALK]
    assert all(w["below_s"]["value"] == 0.01 for w in walk)
    assert ("1.0 % of runs at " + " and ".join(f"{100 * w['mean_distance']['value']:.2f}"
                                               for w in walk) + " cm") in text
    gaps = [100 * (op["mean_distance"]["value"] - w["mean_distance"]["value"]) for w in walk]
    assert (f"{min(gaps):.2f}–{max(gaps):.2f} cm nearer the wall than the set curve's "
            f"4.5 % at {100 * op['mean_distance']['value']:.2f} cm") in text
    less = [c for c in fresh.curve_comparison(rec, combined, fresh.TUNED_WALK[0])
            if c["verdict"] == "less safe"]
    assert [f"{100 * c['mean_distance']['value']:.2f}" for c in less] == ["7.64"]
    assert (f"{100 * less[0]['below_s']['value']:.1f} % against "
            f"{100 * less[0]['against']['value']:.1f} %") in text
    for b in ("ekf-margin", "multi-stage"):            # the preset's random walk
        assert fresh.verdict(rec, op, b) == "not compared (nearer)"
    assert f"{100 * fresh.containment('switching', op):.1f} % of the steps" in text
    assert {f"{100 * fresh.containment('switching', w):.1f}" for w in walk} == {"98.7"}
    assert "**a tie**. The combined-gain" in text and "**lost to the EKF tuned" in text


# -- every number of the generated tables re-derived from the points' runs.csv files
# (tests/page_numbers.py: csv and numpy), not through docs/fresh.py or the frontier code;
# frontier.json only says which folder holds which (curve, knobs) point

SCENARIO_BLOCKS = ("landmark-bias", "adversarial", "drift", "paper", "switching")
HALTED_AT_MOST = 10          # 5 % of 200 runs: the page's "at most 5 % of its runs halted"


@functools.cache
def curve_points(scenario, curve):
    """knob label -> the counted runs of every point of the page's curve ``curve``."""
    walk = re.fullmatch(r"(.*) \(sigma_b=0\.(\d\d) d_max\)", curve)
    folder = f"fresh-{scenario}" + (f"-walk0{walk.group(2)}" if walk else "")
    return _points(RESULTS / folder, walk.group(1) if walk else curve)


@functools.cache
def _points(folder, curve):
    record = json.loads((folder / "frontier.json").read_text(encoding="utf-8"))
    out = {}
    for p in record["points"]:
        if p["curve"] != curve:
            continue
        knob = ", ".join(f"{k}={v}" for k, v in p["knobs"].items() if f"{k}={v}" not in curve)
        rows = [r for r in pn.runs(folder / p["folder"] / "runs.csv")
                if r["controller"] == p["controller"]]
        assert len(rows) == record["runs"] == 200
        out[knob] = pn.counted(rows)
    assert out, (folder, curve)
    return out


def page_curves(scenario):
    return list(dict.fromkeys(r["curve"] for r in pn.table(pn.block(PAGE, f"fresh-{scenario}"))))


def operating(scenario, curve):
    """The curve's least conservative point with at most 5 % of its runs below s (and
    at most 5 % halted), or None."""
    ok = {k: c for k, c in curve_points(scenario, curve).items()
          if c["below_s"][0] <= 0.05 * c["runs"] and c["estimates_lost"] <= HALTED_AT_MOST}
    return min(ok, key=lambda k: ok[k]["mean_distance"][0]) if ok else None


def assert_point_row(row, c):
    assert pn.same(row["runs below s [%]"], *c["below_s"][1:]), row
    assert pn.same(row["deep-violation runs [%]"], *c["deep_violation"][1:]), row
    assert pn.same(row["crashes"], c["crash"][0]), row
    assert pn.same(row["estimate lost (halted)"], c["estimates_lost"]), row
    assert pn.mean_interval_ok(row["mean distance [cm]"], *c["mean_distance"]), row
    assert pn.mean_interval_ok(row["mean of run minima [cm]"], *c["mean_min_distance"]), row


@pytest.mark.parametrize("scenario", SCENARIO_BLOCKS)
def test_each_frontier_table_is_what_the_runs_give(scenario):
    rows = pn.table(pn.block(PAGE, f"fresh-{scenario}"))
    for row in rows:
        assert_point_row(row, curve_points(scenario, row["curve"])[row["knob"]])
    # every point of every curve is on the page
    assert sorted((r["curve"], r["knob"]) for r in rows) == sorted(
        (curve, k) for curve in page_curves(scenario) for k in curve_points(scenario, curve))


def test_the_operating_points_and_their_containment_are_what_the_runs_give():
    rows = pn.table(pn.block(PAGE, "fresh-operating"))
    contained = pn.table(pn.block(PAGE, "fresh-containment"))
    assert [(r["scenario"], r["curve"]) for r in rows] == [
        (r["scenario"], r["curve"]) for r in contained]
    assert {r["scenario"] for r in rows} == set(SCENARIO_BLOCKS)
    for row, share in zip(rows, contained, strict=True):
        op = operating(row["scenario"], row["curve"])
        if op is None:
            assert row["knob"] == share["its ≤ 5 % point"] == "none ≤ 5 %"
            continue
        c = curve_points(row["scenario"], row["curve"])[op]
        assert row["knob"] == op
        assert_point_row(row, c)
        assert share["its ≤ 5 % point"].startswith(op)
        assert pn.same(share["truth in own 3σ set"], 100 * c["containment"][0])


def test_the_goal_table_is_what_the_runs_give():
    for row in pn.table(pn.block(PAGE, "fresh-goal")):
        sc, curve = row["scenario"], row["set curve"]
        op = operating(sc, curve)
        c = curve_points(sc, curve)[op]
        assert row["its ≤ 5 % point"].startswith(op)
        assert pn.same(row["runs below s [%]"], c["below_s"][1])
        assert pn.same(row["mean distance [cm]"], 100 * c["mean_distance"][0])
        assert pn.same(row["truth in own 3σ set"], 100 * c["containment"][0])
        gaps = dict(part.split(": ") for part in
                    row["its distance minus each baseline's ≤ 5 % point [cm]"].split("; "))
        baselines = [b for b in page_curves(sc) if not b.startswith("sets-of-densities")]
        assert sorted(gaps) == sorted(baselines)
        for base, cell in gaps.items():
            base_op = operating(sc, base)
            if base_op is None:
                assert cell == "–"
                continue
            gap = 100 * (c["mean_distance"][0]
                         - curve_points(sc, base)[base_op]["mean_distance"][0])
            assert pn.same(cell, gap) and cell[0] == ("+" if gap > 0 else "-"), (sc, base)


@pytest.mark.parametrize("scenario", SCENARIO_BLOCKS)
def test_the_comparisons_at_equal_distance_are_what_the_runs_give(scenario):
    for rows in pn.tables(pn.block(PAGE, f"fresh-{scenario}-comparisons")):
        first, _, _, against, _ = rows[0]
        set_curve = first.removesuffix(": knob")
        base = against.removesuffix(" at that distance [%]")
        mine, theirs = curve_points(scenario, set_curve), curve_points(scenario, base)
        ok = sorted((c for c in theirs.values() if c["estimates_lost"] <= HALTED_AT_MOST),
                    key=lambda c: c["mean_distance"][0])
        d = np.array([c["mean_distance"][0] for c in ok])
        inside = [k for k, c in mine.items() if c["estimates_lost"] <= HALTED_AT_MOST
                  and d[0] <= c["mean_distance"][0] <= d[-1]]
        assert sorted(r[first] for r in rows) == sorted(inside)
        for row in rows:
            c = mine[row[first]]
            x = c["mean_distance"][0]
            assert pn.mean_interval_ok(row["mean distance [cm]"], *c["mean_distance"])
            assert pn.same(row["runs below s [%]"], *c["below_s"][1:])
            at = [np.interp(x, d, [o["below_s"][i] for o in ok]) for i in (1, 2, 3)]
            assert pn.same(row[against], *at), (row, at)
            want = ("safer" if c["below_s"][3] < at[1] else
                    "less safe" if c["below_s"][2] > at[2] else "overlap")
            assert row["verdict"] == want


def test_the_nominal_table_is_what_the_runs_give():
    for row in pn.table(pn.block(PAGE, "fresh-nominal")):
        sc, curve, knob = row["scenario"], row["set curve"], row["knob"]
        fresh_point = curve_points(sc, curve)[knob]
        tuning = _points(RESULTS / f"frontier-{sc}", curve)[knob]
        assert pn.same(row["runs below s [%], seeds 40000–"], *fresh_point["below_s"][1:])
        assert pn.same(row["same knob, seeds 20000–"], *tuning["below_s"][1:])
        assert pn.same(row["mean distance [cm], 40000– / 20000–"],
                       100 * fresh_point["mean_distance"][0], 100 * tuning["mean_distance"][0])
