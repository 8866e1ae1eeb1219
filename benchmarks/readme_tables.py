"""The speed tables of ``docs/speed.md``, rendered from the committed benchmark JSON.

``python benchmarks/readme_tables.py`` prints them; ``--write`` replaces the tables
between their markers in ``docs/speed.md``; ``tests/test_benchmark_tables.py`` checks
that the page holds exactly these renderings.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"


def _load(name: str) -> dict:
    return json.loads((RESULTS / f"{name}.json").read_text(encoding="utf-8"))


def _us(value: float) -> str:
    return f"{value:.1f}" if value < 100 else f"{value:.0f}"


def speed_table(prediction: dict, distance: dict) -> str:
    """Batched prediction and distances against their straightforward versions."""
    p = prediction["points_per_axis=1"]
    d = distance["us_per_distance"]
    dpp, rebuilt = d["socp_dpp_one_at_a_time"], d["cvxpy_rebuilt_each_call"]
    rows = [
        ("nonlinear prediction (`inflate=False`), 625 sets in one `predict_batch` "
         "(one mapped CasADi call)", p["batch_us_per_set"],
         f"{_us(p['loop_us_per_set'])} µs per set (a loop of `predict`)",
         f"{p['loop_us_per_set'] / p['batch_us_per_set']:.0f}×"),
        ("exact distance, 1000 ellipsoids vs a segment, batched SOCP (one Clarabel solve "
         "per 256)", d["socp_batched"],
         f"{_us(dpp)} µs (one DPP solve each); {_us(rebuilt)} µs (cvxpy rebuilt each call)",
         f"{dpp / d['socp_batched']:.0f}× / {rebuilt / d['socp_batched']:.0f}×"),
        ("exact distance, fast path (`edges`, vectorized)", d["fast_exact_batched (edges)"],
         f"{_us(dpp)} µs (one DPP solve each)",
         f"{dpp / d['fast_exact_batched (edges)']:.0f}×"),
        ("exact distance, half-plane closed form (vectorized)",
         d["closed_form_halfplane_batched"], f"{_us(dpp)} µs",
         f"{dpp / d['closed_form_halfplane_batched']:.0f}×"),
    ]
    lines = ["| what | measured | straightforward implementation, same run | ratio |",
             "|---|---:|---:|---:|"]
    lines += [f"| {what} | {_us(value)} µs per {'set' if 'prediction' in what else 'distance'}"
              f" | {ref} | {ratio} |" for what, value, ref, ratio in rows]
    return "\n".join(lines)


def tables() -> dict[str, str]:
    """Marker name → rendered table."""
    sys.path.insert(0, str(HERE))
    import bench_calls
    import bench_planner

    return {"speed-table": speed_table(_load("prediction"), _load("distance")),
            "calls-table": bench_calls.readme_table(_load("calls")),
            "planner-table": bench_planner.readme_table(_load("planner"))}


def replace_between(text: str, name: str, table: str) -> str:
    """``text`` with what stands between the ``name`` markers replaced by ``table``."""
    start, end = f"<!-- {name}:start -->\n", f"\n<!-- {name}:end -->"
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    return head + start + table + end + tail


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="update docs/speed.md in place")
    args = parser.parse_args()
    rendered = tables()
    if not args.write:
        for table in rendered.values():
            print(table, end="\n\n")
        return
    readme = ROOT / "docs" / "speed.md"
    text = readme.read_text(encoding="utf-8")
    for name, table in rendered.items():
        text = replace_between(text, name, table)
    readme.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
