"""``docs/horizons.md`` says what its result files say.

The hard-state table and the sentence on the issue's targets are rendered from
``benchmarks/results/planner_hard.json``; the campaign table from
``docs/results/horizon-comparison.json``, which is itself recomputed here from the
campaigns' ``runs.csv`` files.
"""

import json
from pathlib import Path

import pytest

from . import page_numbers as pn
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
    assert t["N = 6 nodes evaluated <= 25% of the tree"]["met"]
    assert results["approach"] is not None  # planned with the declared approach rates
    assert (f"N = 6 evaluates "
            f"{100 * t['N = 6 nodes evaluated <= 25% of the tree']['value']:.0f} % of its tree "
            f"against 25 % (61 % with the constant bound), but N = 5 takes "
            f"{t['N = 5 cpu ms <= 1.5']['value']:.1f} ms of CPU against a 1.5 ms "
            f"target") in readme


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


# -- the page's numbers re-derived here from the raw files with csv and numpy
# (tests/page_numbers.py), not through docs/compare_horizons.py or the benchmark script

PAGE = (ROOT / "docs" / "horizons.md").read_text(encoding="utf-8")
HARD = json.loads((ROOT / "benchmarks" / "results" / "planner_hard.json")
                  .read_text(encoding="utf-8"))


def test_the_hard_state_table_is_what_the_benchmark_gives():
    rows = pn.table(pn.block(PAGE, "hard-table"))
    assert [(r["state"], r["horizon"]) for r in rows] == [
        (r["state"], r["horizon_label"]) for r in HARD["rows"]]
    for row, res in zip(rows, HARD["rows"], strict=True):
        n, blocks = res["horizon"], res["blocks"]
        decisions = len(blocks) if blocks else n
        assert pn.same(row["tree"], sum(5**d for d in range(1, decisions + 1)))
        assert pn.same(row["tree"], res["tree_size"])
        assert pn.same(row["evaluated"], res["nodes_evaluated"])
        assert pn.same(row["evaluated, optimum as incumbent"],
                       res["nodes_evaluated_optimal_incumbent"])
        assert pn.same(row["setnmpc ms CPU (wall)"], res["setnmpc_cpu_ms"], res["setnmpc_ms"])
        assert pn.same(row["do-mpc ms CPU (wall)"], res["do_mpc_cpu_ms"], res["do_mpc_ms"])
        assert pn.same(row["do-mpc / setnmpc, CPU"], res["do_mpc_cpu_ms"] / res["setnmpc_cpu_ms"])


def test_the_targets_sentence_is_what_the_benchmark_rows_give():
    text = " ".join(pn.block(PAGE, "targets").split())
    edge = {r["horizon_label"]: r for r in HARD["rows"] if r["state"] == "edge-towards"}
    for label, target in (("N = 5", "1.5"), ("N = 6", "4"),
                          ("N = 10 blocked (1, 1, 2, 2, 4)", "5")):
        r = edge[label]
        assert (f"{label} {r['setnmpc_cpu_ms']:.1f} ms ({r['setnmpc_ms']:.1f} ms wall; "
                f"target {target})") in text
    six = edge["N = 6"]
    assert (f"N = 6 evaluates {100 * six['nodes_evaluated'] / six['tree_size']:.0f} % of the "
            f"tree (target 25 %; "
            f"{100 * six['nodes_evaluated_optimal_incumbent'] / six['tree_size']:.0f} % with the "
            f"optimum itself as incumbent)") in text
    ratios = {r["horizon_label"]: r["do_mpc_cpu_ms"] / r["setnmpc_cpu_ms"] for r in edge.values()}
    worst = min(ratios, key=ratios.get)
    assert (f"do-mpc / setnmpc CPU time at least {ratios[worst]:.2f} (at {worst}; target 3 at "
            f"every horizon)") in text


#: campaign -> the seeds 0..k-1 both horizons finished (the page's "(0–k−1)")
CAMPAIGNS = {"paper": 100, "long": 50}


def test_the_horizon_table_is_what_the_runs_give():
    rows = pn.table(pn.block(PAGE, "horizon-table"))
    assert len(rows) == 12
    for row in rows:
        name = row["campaign (seeds)"].split(" ")[0]
        k = CAMPAIGNS[name]
        assert row["campaign (seeds)"] == f"{name} (0–{k - 1})"
        folder = f"campaign-{name}" + ("-blocked10" if row["horizon"].startswith("N = 10")
                                       else "")
        assert row["horizon"] in ("N = 3", "N = 10 (1, 1, 2, 2, 4)")
        runs = [r for r in pn.runs(ROOT / "docs" / "results" / folder / "runs.csv")
                if r["controller"] == row["controller"] and int(r["seed"]) < k]
        assert sorted(int(r["seed"]) for r in runs) == list(range(k))
        c = pn.counted(runs)
        assert pn.same(row["runs"], k)
        assert pn.same(row["crashes"], c["crash"][0]), row
        assert pn.same(row["estimate lost (halted)"], c["estimates_lost"]), row
        assert pn.same(row["runs below s"], c["below_s"][0]), row
        assert pn.same(row["deep-violation runs"], c["deep_violation"][0]), row
        assert pn.same(row["min distance [cm]"], 100 * c["min_distance"]), row
        assert pn.same(row["mean distance [cm]"], 100 * c["mean_distance"][0]), row
        assert pn.same(row["mean of run minima [cm]"], 100 * c["mean_min_distance"][0]), row
