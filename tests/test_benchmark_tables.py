"""The speed page's tables (``docs/speed.md``) are the ones rendered from the committed JSON."""

import json
from pathlib import Path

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
