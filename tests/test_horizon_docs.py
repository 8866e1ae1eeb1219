"""``docs/horizons.md`` says what its result files say.

The hard-state table and the sentence on the issue's targets are rendered from
``benchmarks/results/planner_hard.json``; the campaign table from
``docs/results/horizon-comparison.json``, which is itself recomputed here from the
campaigns' ``runs.csv`` files.
"""

import json
from pathlib import Path

import pytest

from .scripts import load_script

ROOT = Path(__file__).resolve().parents[1]


def _compare_module():
    return load_script(ROOT / "docs" / "compare_horizons.py", "compare_horizons")


@pytest.fixture(scope="module")
def compare():
    return _compare_module()


def test_page_is_rendered_from_the_result_files(compare):
    page = (ROOT / "docs" / "horizons.md").read_text(encoding="utf-8")
    results = json.loads(compare.OUT.read_text(encoding="utf-8"))
    assert compare.page_text(page, results) == page


def test_comparison_file_matches_the_runs(compare):
    stored = json.loads(compare.OUT.read_text(encoding="utf-8"))
    assert json.loads(json.dumps(compare.compare())) == stored
    for entry in stored.values():
        assert entry["finished_seeds"] >= 1
        for label in ("blocked10", "horizon3"):
            assert all(s["runs"] == entry["finished_seeds"] for s in entry[label].values())
        assert entry["command"] in " ".join(
            (ROOT / "docs" / "horizons.md").read_text(encoding="utf-8").split())


def test_targets_sentence_reports_every_target(compare):
    bench = compare.bench_module()
    results = json.loads(bench.RESULTS.read_text(encoding="utf-8"))
    sentence = bench.targets_sentence(results)
    for key, target in results["targets"].items():
        assert isinstance(target["met"], bool), key
    labels = [r["horizon_label"] for r in results["rows"] if r["state"] == "edge-towards"]
    assert all(label in sentence for label in bench.TARGETS_MS if label in labels)
    assert "% of the tree" in sentence and "do-mpc / setnmpc" in sentence
    for row in results["rows"]:
        assert row["same_value_with_optimal_incumbent"] is True
        assert row["nodes_evaluated_optimal_incumbent"] <= row["tree_size"]
        assert row["nodes_evaluated"] <= row["tree_size"]


def test_readme_says_which_planner_targets_are_not_met():
    results = json.loads((ROOT / "benchmarks" / "results" / "planner_hard.json")
                         .read_text(encoding="utf-8"))
    readme = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    t = results["targets"]
    assert not t["N = 5 cpu ms <= 1.5"]["met"]
    row = next(r for r in results["rows"]
               if r["state"] == "edge-towards" and r["horizon_label"] == "N = 5")
    assert (f"N = 5 takes {t['N = 5 cpu ms <= 1.5']['value']:.1f} ms of CPU against a 1.5 ms "
            f"target and N = 6 evaluates "
            f"{100 * t['N = 6 nodes evaluated <= 25% of the tree']['value']:.0f} % of its tree "
            f"against 25 %") in readme
    assert (f"N = 5 still evaluates {row['nodes_evaluated_optimal_incumbent']:,} of its "
            f"{row['tree_size']:,} nodes") in readme


def test_longer_horizon_sentence_matches_the_comparison():
    record = json.loads((ROOT / "docs" / "results" / "horizon-comparison.json")
                        .read_text(encoding="utf-8"))
    text = " ".join((ROOT / "docs" / "horizons.md").read_text(encoding="utf-8").split())
    p3, p10 = (record["paper"][k]["sets-of-densities"] for k in ("horizon3", "blocked10"))
    l3, l10 = (record["long"][k]["sets-of-densities"] for k in ("horizon3", "blocked10"))
    assert record["paper"]["finished_seeds"] == 100 and record["long"]["finished_seeds"] == 50
    gap = 100 * (p10["mean_distance"] - p3["mean_distance"])
    assert (f"its runs below `s` fall from {p3['runs_with_violation']} to "
            f"{p10['runs_with_violation']} of 100 for {gap:.1f} cm of mean distance, on `long` "
            f"from {l3['runs_with_violation']} to {l10['runs_with_violation']} of 50") in text
    m3, m10 = (record["paper"][k]["ekf-margin"]["runs_with_violation"]
               for k in ("horizon3", "blocked10"))
    assert f"ekf-margin {m3} → {m10} runs below `s` on `paper`" in text
    readme = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    assert (f"takes the set controller's runs below `s` on `paper` from "
            f"{p3['runs_with_violation']} to {p10['runs_with_violation']} of 100 (seeds 0–99) "
            f"for {gap:.1f} cm of mean distance") in readme
