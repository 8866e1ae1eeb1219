"""Frontier sweeps: the spec checks, the intervals against published values, the files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from solvers.experiments import cli
from solvers.experiments._frontier import point_statistics, run_frontier
from solvers.experiments._presets import PRESETS
from solvers.experiments._runs_csv import read_runs
from solvers.experiments._stats import bootstrap_mean_interval, wilson_interval
from solvers.experiments._sweep import DEFAULT_SWEEP, load_sweep, sweep_points


# Newcombe (1998), "Two-sided confidence intervals for the single proportion",
# Statistics in Medicine 17, Table I, method 3 (Wilson score, no continuity correction).
@pytest.mark.parametrize("k, n, low, high", [(81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605),
                                             (0, 20, 0.0000, 0.1611), (1, 29, 0.0061, 0.1718)])
def test_wilson_interval_matches_newcombe(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=6e-5) and hi == pytest.approx(high, abs=6e-5)


def test_bootstrap_interval_matches_normal_theory_for_a_large_sample():
    x = np.random.default_rng(3).normal(2.0, 0.5, 4000)
    lo, hi = bootstrap_mean_interval(x)
    half = 1.959964 * x.std(ddof=1) / np.sqrt(x.size)
    assert lo == pytest.approx(x.mean() - half, rel=2e-3)
    assert hi == pytest.approx(x.mean() + half, rel=2e-3)
    assert bootstrap_mean_interval([0.3, 0.3, 0.3]) == (0.3, 0.3)


def test_interval_arguments_are_checked():
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(3, 2)
    with pytest.raises(ValueError, match="trials"):
        wilson_interval(0, 0)
    with pytest.raises(ValueError, match="two finite"):
        bootstrap_mean_interval([1.0])
    with pytest.raises(ValueError, match="two finite"):
        bootstrap_mean_interval([1.0, np.nan])


def test_default_sweep_points():
    points = sweep_points(DEFAULT_SWEEP)
    assert len(points) == 6 * 2 + 6 + 6
    assert len({p.slug for p in points}) == len(points)
    set_curves = {p.curve for p in points if p.controller == "sets-of-densities"}
    assert set_curves == {"sets-of-densities (filter_gain=kalman)",
                          "sets-of-densities (filter_gain=combined)"}
    p = points[0]
    assert p.settings(PRESETS["paper"].settings).set_kappa == p.knobs[0][1]


@pytest.mark.parametrize("spec, match", [
    ({"ekf-margin": {"margin_kapa": [1.0]}}, "unknown knob 'margin_kapa'"),
    ({"ekf-margin": {"margin_kappa": []}}, "knob 'margin_kappa' has an empty grid"),
    ({"ekf-margin": {}}, "has no knobs"),
    ({"no-such": {"margin_kappa": [1.0]}}, "unknown controller 'no-such'"),
    ({"ekf-margin": {"steps": [10]}}, "unknown knob 'steps'"),
    ({"ekf-margin": {"margin_kappa": [-1.0]}}, "margin_kappa must be"),
    ({"ekf-margin": {"margin_kappa": [1.0, 1.0]}}, "repeats a point"),
    ({"ekf-margin": [{"margin_kappa": [1.0]}, {"margin_kappa": [2.0, 1.0]}]},
     "two grids of a family share a point"),
    ({"sets-of-densities": [{"set_kappa": [1.0], "filter_gain": ["kalman"]},
                            {"filter_gain": ["combined"], "set_kappa": [2.0]}]},
     "same knobs in the same order"),
    ({"ekf-margin": []}, "has no knobs"),
    ({"ekf-margin": [{"margin_kappa": [1.0]}, {}]}, "has no knobs"),
    ({}, "at least one"),
])
def test_bad_sweeps_fail_naming_the_knob(spec, match):
    with pytest.raises(ValueError, match=match):
        sweep_points(spec)


def test_listed_grids_give_exactly_their_points(tmp_path):
    """A family listing grids runs the union of their products, nothing else, in order
    (read from a TOML array of tables, as a user writes it)."""
    spec = tmp_path / "sweep.toml"
    spec.write_text('[[sets-of-densities]]\nset_kappa = [2.0, 2.5]\nfilter_gain = ["kalman"]\n'
                    '[[sets-of-densities]]\nset_kappa = [3.0]\n'
                    'filter_gain = ["kalman", "combined"]\n'
                    '["ekf-margin"]\nmargin_kappa = [3.5]\n')
    points = sweep_points(load_sweep(spec))
    assert [(p.controller, dict(p.knobs)) for p in points] == [
        ("sets-of-densities", {"set_kappa": 2.0, "filter_gain": "kalman"}),
        ("sets-of-densities", {"set_kappa": 2.5, "filter_gain": "kalman"}),
        ("sets-of-densities", {"set_kappa": 3.0, "filter_gain": "kalman"}),
        ("sets-of-densities", {"set_kappa": 3.0, "filter_gain": "combined"}),
        ("ekf-margin", {"margin_kappa": 3.5})]
    # the same points as the one grid they came from, minus the ones not listed
    full = sweep_points({"sets-of-densities": {"set_kappa": [2.0, 2.5, 3.0],
                                               "filter_gain": ["kalman", "combined"]}})
    assert {p.slug for p in points[:4]} < {p.slug for p in full}


def test_bad_sweep_file_fails_before_any_run(tmp_path, capsys):
    spec = tmp_path / "sweep.toml"
    spec.write_text('[multi-stage]\nmultistage_kapa = [1.0]\n')
    out = tmp_path / "fr"
    code = cli.main(["frontier", "--runs", "2", "--sweep", str(spec), "--out", str(out)])
    assert code == cli.EXIT_USAGE
    assert "multistage_kapa" in capsys.readouterr().err
    assert not out.exists()


def test_frontier_files_and_statistics(tmp_path):
    # ekf-margin as two listed grids (end to end); multi-stage as one grid
    sweep = {"ekf-margin": [{"margin_kappa": [0.0]}, {"margin_kappa": [3.0]}],
             "multi-stage": {"multistage_kappa": [1.0]}}
    sc = PRESETS["paper"].with_steps(25)
    record = run_frontier(sc, 3, 40, tmp_path, sweep, workers=1, progress=False)
    assert json.loads((tmp_path / "frontier.json").read_text()) == record
    assert (tmp_path / "frontier.png").stat().st_size > 0
    assert [p["curve"] for p in record["points"]] == ["ekf-margin"] * 2 + ["multi-stage"]
    for p in record["points"]:
        rows = read_runs(tmp_path / p["folder"] / "runs.csv")
        assert sorted(r["seed"] for r in rows) == [40, 41, 42]
        below = sum(bool(r["violation"]) for r in rows)
        assert p["below_s"]["count"] == below and p["below_s"]["value"] == below / 3
        assert p["mean_distance"]["value"] == pytest.approx(
            np.mean([r["mean_distance"] for r in rows]))
        lo, hi = p["mean_min_distance"]["low"], p["mean_min_distance"]["high"]
        assert lo <= p["mean_min_distance"]["value"] <= hi
        assert p["runs"] == 3
    # the same command again resumes: nothing new runs, the same record
    again = run_frontier(sc, 3, 40, tmp_path, sweep, workers=1, progress=False)
    assert again == record


def test_point_statistics_of_no_runs():
    with pytest.raises(ValueError, match="no runs"):
        point_statistics([])


def _panel_record(scenario, curves):
    stat = {"value": 0.08, "low": 0.079, "high": 0.081}
    pts = [{"curve": c, "knobs": {"kappa": k}, "mean_distance": {**stat, "value": 0.07 + 0.01 * k},
            "below_s": {"value": 0.1 / (1 + k), "low": 0.0, "high": 0.2}}
           for c in curves for k in (1.0, 2.0)]
    return {"scenario": scenario, "runs": 10, "seed": 5, "safety_distance": 0.05,
            "points": pts}


def test_frontier_panels_keep_one_colour_per_curve():
    from solvers.experiments._frontier_plots import frontier_panels

    records = {"a": _panel_record("a", ["x", "y"]), "b": _panel_record("b", ["y", "z"])}
    fig = frontier_panels(records)
    panels = fig.axes
    assert len(panels) == 2                       # one row, no spare cell
    colours = [{ln.get_label(): ln.get_color() for ln in ax.get_lines()
                if not ln.get_label().startswith("_")} for ax in panels]
    assert set(colours[0]) == {"x", "y"} and set(colours[1]) == {"y", "z"}
    assert colours[0]["y"] == colours[1]["y"] != colours[1]["z"]
    # one legend, on the last panel, naming every curve of every panel once
    assert [ax.get_legend() is not None for ax in panels] == [False, True]
    assert sorted(t.get_text() for t in panels[1].get_legend().get_texts()) == ["x", "y", "z"]
    assert "seeds 5–14" in fig.get_suptitle()
    four = frontier_panels({k: _panel_record(k, ["x"]) for k in "abcd"}, title="T")
    assert len(four.axes) == 6 and four.get_suptitle() == "T"
    assert four.axes[5].get_legend() is not None and not four.axes[4].axison


def test_frontier_panels_refuse_nothing():
    from setnmpc.errors import InvalidInputError
    from solvers.experiments._frontier_plots import frontier_panels

    with pytest.raises(InvalidInputError, match="records"):
        frontier_panels({})
