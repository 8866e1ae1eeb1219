"""The profile table of ``docs/speed.md`` is the one rendered from the committed JSON."""

import json
from pathlib import Path

from .scripts import load_script

ROOT = Path(__file__).resolve().parents[1]
SPEED = ROOT / "docs" / "speed.md"


def test_profile_table_matches_the_json():
    module = load_script(ROOT / "benchmarks" / "profile_planner.py", "profile_planner")
    results = json.loads(module.RESULTS.read_text(encoding="utf-8"))
    page = SPEED.read_text(encoding="utf-8")
    table = page.split("<!-- profile-table:start -->\n", 1)[1].split(
        "\n<!-- profile-table:end -->", 1)[0]
    assert table == module.table(results)
    for row in results["rows"]:
        nodes = row["nodes_evaluated"] + row["incumbent_evaluations"]
        # the parts add up to the instrumented plan's CPU time
        assert abs(sum(row["us_per_node"].values()) * nodes * 1e-3 - row["cpu_ms"]) \
            <= 1e-6 * row["cpu_ms"]
        assert row["load_average"] >= 0
    # the floor loop at the kernel cache's flags computes the kernel's own bits
    assert results["floor"]["-O2"]["bitwise_equal_to_kernel"] is True
