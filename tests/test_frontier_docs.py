"""The committed frontiers: files consistent with their runs, the verdicts and tables from them.

The study moved from the README to ``docs/verdicts.md`` (the long runs to
``docs/long_runs.md``); the README keeps a short verdict whose numbers are checked here too.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from solvers.experiments._frontier import curve_comparison, frontier_record
from solvers.experiments._sweep import DEFAULT_SWEEP, SweepPoint, sweep_points
from solvers.experiments._tables import (
    curve_comparison_table,
    frontier_table,
    operating_point_table,
)

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
VERDICTS = (ROOT / "docs" / "verdicts.md").read_text(encoding="utf-8")
LONG_RUNS = (ROOT / "docs" / "long_runs.md").read_text(encoding="utf-8")
PAGE = ROOT / "docs" / "frontiers.md"
#: The scenarios whose frontiers the verdicts page reports, in its order.
FRONTIERS = ("paper", "landmark-bias", "switching", "adversarial")
#: Further frontiers of docs/frontiers.md: `long`, and `switching` with another EKF
#: random walk (their baselines are compared with the set curves of `switching`).
EXTRA = ("long", "switching-walk003", "switching-walk01", "switching-walk10",
         "adversarial-walk003", "adversarial-walk032", "paper-walk003", "switching-heldout",
         "long-walk003", "long-walk032")
SET_CURVES = ("sets-of-densities (filter_gain=combined)", "sets-of-densities (filter_gain=kalman)")
BASELINES = ("ekf-margin", "multi-stage")


def _record(name: str) -> dict:
    path = ROOT / "docs" / "results" / f"frontier-{name}" / "frontier.json"
    return json.loads(path.read_text())


@pytest.mark.parametrize("name", FRONTIERS + EXTRA)
def test_frontier_json_is_what_its_runs_give(name):
    record = _record(name)
    folder = ROOT / "docs" / "results" / f"frontier-{name}"
    points = [SweepPoint(p["controller"], tuple(p["knobs"].items())) for p in record["points"]]
    assert [p.slug for p in points] == [p["folder"] for p in record["points"]]
    # every point is one of the default sweep's (a frontier may have run a part of it)
    assert {p.slug for p in points} <= {p.slug for p in sweep_points(DEFAULT_SWEEP)}
    again = frontier_record(record["scenario"], record["runs"], record["seed"],
                            [(p, folder / p.slug) for p in points], record["safety_distance"])
    assert again == record
    assert (folder / "frontier.png").exists()


def test_verdict_operating_points_match_the_frontiers():
    table = operating_point_table({name: _record(name) for name in FRONTIERS})
    for line in table.splitlines()[2:]:
        assert line in VERDICTS, f"docs/verdicts.md lacks the measured row {line!r}"
    for name in FRONTIERS:
        r = _record(name)
        # made before structured mean sets: the preset has changed, a TOML file keeps
        # the model these two frontiers were made with
        scenario = {"landmark-bias": "docs/scenarios/landmark-bias-per-update.toml",
                    "adversarial": "docs/scenarios/adversarial-per-step.toml"}.get(
                name, f"docs/scenarios/{name}-round2-defaults.toml")  # the knobs as made
        assert (f"setnmpc frontier --scenario {scenario} --runs {r['runs']} --seed {r['seed']} "
                f"--out docs/results/frontier-{name}") in VERDICTS + PAGE.read_text("utf-8")


def test_frontier_page_holds_every_table():
    page = PAGE.read_text(encoding="utf-8")
    for name in FRONTIERS + EXTRA:
        for line in frontier_table(_record(name)).splitlines()[2:]:
            assert line in page, f"docs/frontiers.md lacks the row {line!r} of {name}"


@pytest.mark.parametrize("name", FRONTIERS)
def test_multi_stage_tracks_ekf_margin_within_the_intervals(name):
    """docs/verdicts.md says so: at every κ the two curves' intervals overlap."""
    points = _record(name)["points"]
    ekf = {p["knobs"]["margin_kappa"]: p for p in points if p["controller"] == "ekf-margin"}
    multi = [p for p in points if p["controller"] == "multi-stage"]
    assert multi
    for p in multi:
        e = ekf[p["knobs"]["multistage_kappa"]]
        for key in ("below_s", "mean_distance"):
            assert p[key]["low"] <= e[key]["high"] and e[key]["low"] <= p[key]["high"]


def _point(curve, kappa, distance, rate, low, high, lost=0, runs=200):
    return {"curve": curve, "knobs": {"kappa": kappa}, "runs": runs, "estimates_lost": lost,
            "mean_distance": {"value": distance, "low": distance, "high": distance},
            "below_s": {"value": rate, "low": low, "high": high}}


def test_curve_comparison_interpolates_by_hand():
    """Worked by hand: B runs from (6 cm, 90 % [80, 95]) to (8 cm, 10 % [5, 20])."""
    record = {"points": [
        _point("B", 0, 0.06, 0.9, 0.8, 0.95), _point("B", 1, 0.08, 0.1, 0.05, 0.2),
        _point("A", 0, 0.07, 0.2, 0.1, 0.3),       # B at 7 cm: 50 % [42.5, 57.5] -> safer
        _point("A", 1, 0.075, 0.5, 0.45, 0.55),    # B at 7.5 cm: 30 % [23.75, 38.75] -> less
        _point("A", 2, 0.079, 0.1, 0.05, 0.2),     # B at 7.9: 14 % [8.75, 23.75] -> overlap
        _point("A", 3, 0.09, 0.0, 0.0, 0.02),      # beyond B's range: not compared
        _point("A", 4, 0.065, 0.0, 0.0, 0.02, lost=20)]}  # halted in 10 %: not compared
    got = curve_comparison(record, "A", "B")
    assert [c["knobs"]["kappa"] for c in got] == [0, 1, 2]
    assert [c["verdict"] for c in got] == ["safer", "less safe", "overlap"]
    assert got[0]["against"] == pytest.approx({"value": 0.5, "low": 0.425, "high": 0.575})
    assert got[1]["against"] == pytest.approx({"value": 0.3, "low": 0.2375, "high": 0.3875})
    with pytest.raises(ValueError, match="no curve 'C'"):
        curve_comparison(record, "C", "B")


def test_frontier_page_holds_every_comparison():
    page = PAGE.read_text(encoding="utf-8")
    for name in FRONTIERS + EXTRA:
        record = _record(name)
        if "-walk" in name:  # its ekf-margin against the base scenario's set curves
            base = name.split("-walk")[0]
            sets = [p for p in _record(base)["points"] if p["curve"] in SET_CURVES]
            record = {**record, "points": sets + record["points"]}
        curves = {p["curve"] for p in record["points"]}
        for curve in SET_CURVES:
            for against in BASELINES:
                if {curve, against} - curves or not curve_comparison(record, curve, against):
                    continue
                for line in curve_comparison_table(record, curve, against).splitlines()[2:]:
                    assert line in page, f"docs/frontiers.md lacks {line!r} ({name})"


def _compared(name, curve, kappa):
    """The comparison row of ``curve`` at ``set_kappa=kappa`` in frontier ``name``."""
    record = _record(name)
    if "-walk" in name:
        base = name.split("-walk")[0]
        sets = [p for p in _record(base)["points"] if p["curve"] in SET_CURVES]
        record = {**record, "points": sets + record["points"]}
    rows = curve_comparison(record, f"sets-of-densities (filter_gain={curve})", "ekf-margin")
    return next(r for r in rows if r["knobs"]["set_kappa"] == kappa)


def _pct(stat, interval=True):
    text = f"{100 * stat['value']:.1f} %"
    return f"{text} [{100 * stat['low']:.1f}, {100 * stat['high']:.1f}]" if interval else text


def _quotes(text, name, curve, kappa, own, other):
    """Whether ``text`` quotes the comparison of ``curve`` at ``set_kappa=kappa`` in ``name``."""
    row = _compared(name, curve, kappa)
    text = " ".join(text.split())
    if own:
        mine = row["below_s"]
        assert (f"{100 * mine['value']:.1f} % of runs [{100 * mine['low']:.1f}, "
                f"{100 * mine['high']:.1f}]" in text or _pct(mine) in text), (name, mine)
    theirs = _pct(row["against"], interval=other)
    assert theirs in text, (name, theirs)
    assert f"{100 * row['mean_distance']['value']:.2f} cm" in text, name


@pytest.mark.parametrize("name, curve, kappa, own, other", [
    ("switching", "combined", 2.0, True, True),
    ("switching-walk003", "combined", 2.0, False, True),
    ("adversarial", "kalman", 2.0, True, True),
    ("adversarial-walk003", "kalman", 2.0, False, True),
    ("adversarial-walk032", "kalman", 2.5, False, False),
    ("paper", "kalman", 0.0, True, False),
    ("switching-heldout", "combined", 2.0, True, True),
])
def test_verdict_prose_quotes_the_comparisons(name, curve, kappa, own, other):
    """The figures the verdicts quote are the comparison tables' figures."""
    _quotes(VERDICTS, name, curve, kappa, own, other)


@pytest.mark.parametrize("name, curve, kappa, own, other", [
    ("paper", "kalman", 0.0, True, False),
    ("switching-walk003", "combined", 2.0, True, True),
])
def test_readme_verdict_quotes_the_comparisons(name, curve, kappa, own, other):
    """The README's short verdict of rounds one and two (now on the verdicts page) quotes
    the same figures."""
    _quotes(VERDICTS, name, curve, kappa, own, other)


def test_long_runs_crash_counts():
    points = _record("long")["points"]
    sets = [p for p in points if p["curve"] == "sets-of-densities (filter_gain=kalman)"
            and p["knobs"]["set_kappa"] >= 2.0]
    assert sets and all(p["crash"]["count"] == 0 and p["estimates_lost"] == p["runs"]
                        for p in sets)
    crashes = [p["crash"]["count"] for p in points if p["controller"] != "sets-of-densities"]
    text = " ".join(LONG_RUNS.split())
    assert f"in {min(crashes)} to {max(crashes)} of 50 runs" in text
    for name, walk in (("long-walk003", "0.03"), ("long-walk032", "0.32")):
        counts = [p["crash"]["count"] for p in _record(name)["points"]]
        assert f"σ_b = {walk}·d_max: {min(counts)} to {max(counts)} of 50" in text


def test_landmark_bias_sentences_match_the_runs():
    import csv

    record = _record("landmark-bias")
    folder = ROOT / "docs" / "results" / "frontier-landmark-bias"
    lost = []
    for p in record["points"]:
        if p["controller"] != "sets-of-densities":
            continue
        with (folder / p["folder"] / "runs.csv").open(encoding="utf-8") as handle:
            lost += [int(r["estimate_lost_step"]) for r in csv.DictReader(handle)]
    assert min(lost) >= 0                              # every run halts
    text = " ".join(VERDICTS.split())
    assert (f"Every one of the {len(lost):,} runs of the twelve set points halts with its "
            f"estimate lost, between steps {min(lost)} and {max(lost)}") in text
    assert (f"every one of the {len(lost):,} runs of the twelve set points halts with its "
            "estimate lost") in text
    ekf = next(p for p in record["points"] if p["curve"] == "ekf-margin"
               and p["knobs"]["margin_kappa"] == 3.0)
    assert (f"ekf-margin reaches {100 * ekf['below_s']['value']:.0f} % below `s` at "
            f"{100 * ekf['mean_distance']['value']:.2f} cm (κ = 3)") in text
