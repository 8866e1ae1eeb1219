"""The speed page's tables (``docs/speed.md``) are the ones rendered from the committed JSON."""

import json
from pathlib import Path

from . import page_numbers as pn
from .scripts import load_script

ROOT = Path(__file__).resolve().parents[1]
#: The speed study moved from the README to its own page.
SPEED = ROOT / "docs" / "speed.md"


def _bench_module():
    return load_script(ROOT / "benchmarks" / "bench_planner.py", "bench_planner")


def test_planner_table_matches_the_json():
    bench = _bench_module()
    results = json.loads(bench.RESULTS.read_text(encoding="utf-8"))
    readme = SPEED.read_text(encoding="utf-8")
    table = readme.split("<!-- planner-table:start -->\n", 1)[1].split(
        "\n<!-- planner-table:end -->", 1)[0]
    assert table == bench.readme_table(results)
    for row in results["rows"]:
        # the compiled kernels choose the numpy reference's input sequences
        assert row["numpy_same_sequences"] is True
        assert row["compiled_ms"] > 0 and row["tree_size"] == sum(5**d for d in
                                                                  range(1, row["horizon"] + 1))


def test_speed_tables_match_the_json():
    module = load_script(ROOT / "benchmarks" / "readme_tables.py", "readme_tables")
    readme = SPEED.read_text(encoding="utf-8")
    for name, table in module.tables().items():
        assert module.replace_between(readme, name, table) == readme, name
    calls = json.loads((ROOT / "benchmarks" / "results" / "calls.json").read_text())["calls"]
    for name in ("Ellipsoid 3-D", "exact_distance(E, HalfPlane)", "predict, inflate=False"):
        assert calls[name]["us"] > 0


def test_campaign_timing_matches_its_file():
    timing = json.loads((ROOT / "docs" / "results" / "compare-100-timing.json").read_text())
    readme = " ".join(SPEED.read_text(encoding="utf-8").split())
    assert f"took {timing['wall_seconds']:.1f} s on this machine" in readme
    assert timing["rows_identical_to_docs_campaign_paper"] is True


# -- the tables' numbers re-derived here from the benchmark JSON (tests/page_numbers.py),
# ratios recomputed, not through the benchmark scripts' renderers

PAGE = SPEED.read_text(encoding="utf-8")


def _results(name):
    return json.loads((ROOT / "benchmarks" / "results" / f"{name}.json")
                      .read_text(encoding="utf-8"))


def test_the_speed_table_is_what_the_benchmarks_give():
    pred = _results("prediction")["points_per_axis=1"]
    dist = _results("distance")
    us = dist["us_per_distance"]
    rows = pn.table(pn.block(PAGE, "speed-table"))
    assert len(rows) == 4
    first, socp, edges, closed = rows
    assert f"{pred['batch_size']} sets in one `predict_batch`" in first["what"]
    assert pn.same(first["measured"], pred["batch_us_per_set"])
    assert pn.same(first["straightforward implementation, same run"], pred["loop_us_per_set"])
    assert pn.same(first["ratio"], pred["loop_us_per_set"] / pred["batch_us_per_set"])
    dpp, rebuilt = us["socp_dpp_one_at_a_time"], us["cvxpy_rebuilt_each_call"]
    assert f"{dist['batch']} ellipsoids vs a segment" in socp["what"]
    assert pn.same(socp["measured"], us["socp_batched"])
    assert pn.same(socp["straightforward implementation, same run"], dpp, rebuilt)
    assert pn.same(socp["ratio"], dpp / us["socp_batched"], rebuilt / us["socp_batched"])
    for row, key in ((edges, "fast_exact_batched (edges)"),
                     (closed, "closed_form_halfplane_batched")):
        assert pn.same(row["measured"], us[key])
        assert pn.same(row["straightforward implementation, same run"], dpp)
        assert pn.same(row["ratio"], dpp / us[key])


def test_the_calls_table_is_what_the_benchmark_gives():
    calls = _results("calls")["calls"]
    rows = pn.table(pn.block(PAGE, "calls-table"))
    assert [r["one call"].strip("`") for r in rows] == list(calls)
    for row in rows:
        c = calls[row["one call"].strip("`")]
        assert pn.same(row["µs"], c["us"])
        if c["straightforward_us"] is None:
            assert row["straightforward path, same run"] == row["ratio"] == "–"
        else:
            assert pn.same(row["straightforward path, same run"], c["straightforward_us"])
            assert pn.same(row["ratio"], c["straightforward_us"] / c["us"])


PLANNER_ROWS = {"setnmpc, compiled kernel, closed loop": "compiled_ms",
                "setnmpc, interpreted kernel, closed loop": "interpreted_ms",
                "setnmpc, numpy path (`kernel=\"batched\"`), closed loop": "batched_ms",
                "setnmpc, batched SOCP distance (`distance=\"socp\"`), closed loop": "socp_ms",
                "straightforward numpy implementation (centre Jacobian)": "numpy_ms",
                "do-mpc robust multi-stage NMPC, per step": "do-mpc_ms",
                "setnmpc, compiled, fixed state, no warm start": "compiled_fixed_state_ms"}


def test_the_planner_table_is_what_the_benchmark_gives():
    results = _results("planner")
    text = pn.block(PAGE, "planner-table")
    rows = pn.table(text)
    by_horizon = {f"N = {r['horizon']}": r for r in results["rows"]}
    assert [k for k in rows[0] if k.startswith("N = ")] == list(by_horizon)
    assert [r["ms per plan (ratio to compiled)"] for r in rows] == list(PLANNER_ROWS)
    for row in rows:
        key = PLANNER_ROWS[row["ms per plan (ratio to compiled)"]]
        for label, res in by_horizon.items():
            ms = res[key]
            if key in ("compiled_ms", "compiled_fixed_state_ms"):
                assert pn.same(row[label], ms), (key, label)
            else:
                assert pn.same(row[label], ms, ms / res["compiled_ms"]), (key, label)
    cold = results["cold_start"]
    assert (f"first plan {1000 * cold['first_plan_s']:.0f} ms after the imports "
            f"({1000 * cold['import_s']:.0f} ms), path `{cold['path']}`") in text
