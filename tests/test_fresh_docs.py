"""``docs/fresh.md``: the fresh-seed frontiers are what their runs give, ran the sweeps their
documented commands name, and every generated block of the page and the README line is
rendered from them (``docs/fresh.py``)."""

import importlib.util
import json
from pathlib import Path

import pytest

from solvers.experiments._frontier import frontier_record
from solvers.experiments._sweep import SweepPoint, load_sweep, sweep_points

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGE = (ROOT / "docs" / "fresh.md").read_text(encoding="utf-8")
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: folder -> the sweep file its documented command names
FOLDERS = {"fresh-landmark-bias": "sweep-fresh-landmark-bias.toml",
           "fresh-adversarial": "sweep-fresh-adversarial.toml",
           "fresh-drift": "sweep-fresh-drift.toml",
           "fresh-adversarial-walk001": "sweep-near-constant-ekf.toml",
           "fresh-drift-walk001": "sweep-near-constant-ekf.toml"}


@pytest.fixture(scope="module")
def fresh():
    spec = importlib.util.spec_from_file_location("fresh", ROOT / "docs" / "fresh.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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
