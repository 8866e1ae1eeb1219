"""The configuration-selection rule: hand-built frontiers with a known answer, the committed
tuning frontiers, and bad rules refused naming the argument."""

import json
from pathlib import Path

import pytest

from solvers.experiments._select import load_frontiers, select_configurations
from solvers.experiments.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _point(controller, kappa, below, distance, lost=0, runs=200):
    return {"controller": controller, "curve": controller, "knobs": {"k": kappa},
            "runs": runs, "below_s": {"value": below}, "deep_violation": {"value": 0.0},
            "crash": {"value": 0.0}, "mean_distance": {"value": distance},
            "mean_min_distance": {"value": distance / 2}, "estimates_lost": lost}


def _frontiers():
    # family "a": k=1 passes on f1 but fails on f2 (8 %); k=2 passes both, worst distance
    # 0.09 (f2); k=3 passes both, worst 0.10 -> the rule must pick k=2.
    # family "b": k=1 halts 20 of 200 runs on f2 (10 %) -> excluded although no run goes
    # below s; k=2 passes -> chosen. Family "c" has one point, failing -> None.
    f1 = {"points": [_point("a", 1, 0.01, 0.07), _point("a", 2, 0.0, 0.08),
                     _point("a", 3, 0.0, 0.10), _point("b", 1, 0.0, 0.05),
                     _point("b", 2, 0.02, 0.06), _point("c", 1, 0.5, 0.05)]}
    f2 = {"points": [_point("a", 1, 0.08, 0.06), _point("a", 2, 0.04, 0.09),
                     _point("a", 3, 0.01, 0.095), _point("b", 1, 0.0, 0.05, lost=20),
                     _point("b", 2, 0.03, 0.07), _point("c", 1, 0.02, 0.05),
                     _point("d", 1, 0.0, 0.05)]}
    return {"f1": f1, "f2": f2}


def test_the_rule_picks_the_known_answer():
    chosen = select_configurations(_frontiers())
    assert chosen["a"].knobs == {"k": 2}
    assert chosen["a"].worst_frontier == "f2" and chosen["a"].worst_metric == 0.04
    assert chosen["a"].worst_cost == pytest.approx(0.09)
    assert chosen["b"].knobs == {"k": 2}
    assert chosen["c"] is None
    assert "d" not in chosen  # not run on every frontier
    # a looser target admits a's k=1 (worst 8 %, worst distance 0.07 < 0.09)
    assert select_configurations(_frontiers(), target=0.10)["a"].knobs == {"k": 1}
    # the cost can be the mean of run minima (half the distances here: the same order)
    assert select_configurations(_frontiers(), cost="mean_min_distance")["a"].knobs == {"k": 2}


def test_the_rule_gives_the_committed_blind_choice_on_the_paper_and_switching_frontiers():
    chosen = select_configurations(load_frontiers([ROOT / "docs/results/frontier-paper",
                                                   ROOT / "docs/results/frontier-switching"]))
    assert chosen["sets-of-densities"].knobs == {"set_kappa": 3.0, "filter_gain": "combined"}
    assert chosen["ekf-margin"].knobs == {"margin_kappa": 3.5}
    assert chosen["multi-stage"].knobs == {"multistage_kappa": 3.5}


@pytest.mark.parametrize("kwargs, argument", [({"metric": "below"}, "metric"),
                                              ({"cost": "distance"}, "cost"),
                                              ({"target": 1.5}, "target"),
                                              ({"target": True}, "target")])
def test_a_bad_rule_is_refused_naming_its_argument(kwargs, argument):
    with pytest.raises(ValueError) as info:
        select_configurations(_frontiers(), **kwargs)
    assert info.value.argument == argument


def test_the_command_reports_a_bad_rule_and_a_missing_folder(tmp_path, capsys):
    assert main(["select", str(tmp_path), "--metric", "nonsense"]) == 2
    assert "unknown metric 'nonsense'" in capsys.readouterr().err
    assert main(["select", str(tmp_path / "missing")]) == 2
    assert "cannot read the frontier" in capsys.readouterr().err
    folder = tmp_path / "f1"
    folder.mkdir()
    (folder / "frontier.json").write_text(json.dumps(_frontiers()["f1"]))
    assert main(["select", str(folder)]) == 0
    assert "| a " in capsys.readouterr().out
