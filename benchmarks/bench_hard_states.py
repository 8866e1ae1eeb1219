"""Planner benchmark on fixed states that defeat pruning (issue 25), against do-mpc.

The walking robot along the wall ``y = 0``, ``|U| = 5``, the paper's reward.
Fixed states, each planned from scratch (no warm start from a previous plan):

* ``edge-towards`` — 8 cm from the wall heading −5° (towards it), the hardest
  state of the issue;
* ``safety-towards`` — 5.5 cm, just outside the 5 cm safety distance, heading −10°;
* ``wide`` — a wide set: ±3 cm, ±5° of means around 9 cm, heading 0;
* ``rank-one`` — a structured (singular) set: the means spread along the heading
  only (±6°), 7 cm from the wall.

Horizons ``N = 3 … 8`` (one tree level per step) and blocked horizons of 10 and 15
steps (``blocks = (1, 1, 2, 2, 4)`` and ``(1, 2, 3, 4, 5)``: five levels each).
Per plan: the median time of :class:`solvers.DiscreteMaxMinPlanner` (compiled
kernel), the nodes it evaluated (with its own first incumbent, the greedy dive),
and the nodes it evaluates when handed the optimum itself as warm start — the
fewest any search order can evaluate with the same bounds. do-mpc (robust
multi-stage NMPC of the same task, point states, its own horizon of the same
number of steps, robust horizon 1) is timed in the same run, interleaved round by
round (median ``make_step`` over its own closed loop from the state's centre).

Run: ``python benchmarks/bench_hard_states.py [--quick]``; writes
``benchmarks/results/planner_hard.json``; ``--table`` prints the markdown table.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "planner_hard.json"
#: ``(label, horizon, blocks)`` of every horizon measured.
HORIZONS = [*((f"N = {n}", n, None) for n in range(3, 9)),
            ("N = 10 blocked (1, 1, 2, 2, 4)", 10, (1, 1, 2, 2, 4)),
            ("N = 15 blocked (1, 2, 3, 4, 5)", 15, (1, 2, 3, 4, 5))]
#: The issue's targets (medians on the hardest state, ``edge-towards``).
TARGETS_MS = {"N = 5": 1.5, "N = 6": 4.0, "N = 10 blocked (1, 1, 2, 2, 4)": 5.0}
TARGET_NODE_FRACTION_N6 = 0.25
TARGET_DO_MPC_RATIO = 3.0


def states() -> dict:
    """The fixed states, by name."""
    import setnmpc as sn

    deg = np.deg2rad
    cov = np.diag([0.003**2, 0.003**2, deg(0.5) ** 2])
    return {
        "edge-towards": sn.GaussianSet(sn.Ellipsoid(
            [0.0, 0.08, deg(-5)], np.diag([0.005**2, 0.005**2, deg(0.5) ** 2])), cov),
        "safety-towards": sn.GaussianSet(sn.Ellipsoid(
            [0.0, 0.055, deg(-10)], np.diag([0.002**2, 0.002**2, deg(0.5) ** 2])), cov),
        "wide": sn.GaussianSet(sn.Ellipsoid(
            [0.0, 0.09, 0.0], np.diag([0.03**2, 0.03**2, deg(5) ** 2])), cov),
        "rank-one": sn.GaussianSet(sn.Ellipsoid(
            [0.0, 0.07, 0.0], np.diag([0.0, 0.0, deg(6) ** 2])), cov),
    }


def _plan_times(planner, problem, state, rounds: int) -> tuple[list[float], object]:
    times, plan = [], None
    for _ in range(rounds):
        planner.reset()
        t0 = time.perf_counter()
        plan = planner.solve(problem, state)
        times.append(time.perf_counter() - t0)
    return times, plan


def bench(rounds: int, steps: int, quick: bool) -> list[dict]:
    """One row per (state, horizon), setnmpc and do-mpc interleaved round by round."""
    from bench_planner import do_mpc_controller, do_mpc_loop  # benchmarks/ is on the path

    from formulations.scenarios import paper_scenario
    from solvers import DiscreteMaxMinPlanner

    sc = paper_scenario()
    horizons = HORIZONS[:4] + HORIZONS[6:7] if quick else HORIZONS
    rows = []
    for label, horizon, blocks in horizons:
        problem = sc.problem(horizon=horizon, blocks=blocks)
        planner = DiscreteMaxMinPlanner(kernel="compiled")
        mpc = do_mpc_controller(sc, horizon)
        big = horizon >= 7 and blocks is None
        n_rounds = 1 if big else rounds
        for name, state in states().items():
            planner.solve(problem, state)  # warm-up: compile, maps, caches
            setnmpc_s: list[float] = []
            dompc_s: list[float] = []
            plan = None
            for _ in range(n_rounds):
                times, plan = _plan_times(planner, problem, state, 1 if big else 3)
                setnmpc_s.extend(times)
                if mpc is not None:
                    dompc_s.append(float(np.median(do_mpc_loop(sc, mpc, steps, state))))
            oracle = DiscreteMaxMinPlanner(kernel="compiled").solve(
                problem, state, warm_start=plan.indices)
            row = {"state": name, "horizon_label": label, "horizon": horizon,
                   "blocks": None if blocks is None else list(blocks),
                   "tree_size": plan.stats["tree_size"],
                   "nodes_evaluated": plan.stats["nodes_evaluated"],
                   "incumbent_evaluations": plan.stats["incumbent_evaluations"],
                   "nodes_evaluated_optimal_incumbent": oracle.stats["nodes_evaluated"],
                   "value": plan.value, "same_value_with_optimal_incumbent":
                       bool(abs(oracle.value - plan.value) <= 1e-12 * abs(plan.value)),
                   "path": plan.stats["path"], "samples": len(setnmpc_s),
                   "setnmpc_ms": 1e3 * float(np.median(setnmpc_s)),
                   "do_mpc_ms": 1e3 * float(np.median(dompc_s)) if dompc_s else None}
            rows.append(row)
            print(json.dumps(row), flush=True)
    return rows


def targets(rows: list[dict]) -> dict:
    """Each target of the issue on ``edge-towards``: the measured value and whether met."""
    hard = {r["horizon_label"]: r for r in rows if r["state"] == "edge-towards"}
    out = {}
    for label, limit in TARGETS_MS.items():
        if label in hard:
            ms = hard[label]["setnmpc_ms"]
            out[f"{label} ms <= {limit}"] = {"value": ms, "met": ms <= limit}
    if "N = 6" in hard:
        frac = hard["N = 6"]["nodes_evaluated"] / hard["N = 6"]["tree_size"]
        out[f"N = 6 nodes evaluated <= {TARGET_NODE_FRACTION_N6:.0%} of the tree"] = {
            "value": frac, "met": frac <= TARGET_NODE_FRACTION_N6}
    ratios = [r["do_mpc_ms"] / r["setnmpc_ms"] for r in hard.values() if r["do_mpc_ms"]]
    if ratios:
        out[f"do-mpc / setnmpc >= {TARGET_DO_MPC_RATIO} at every horizon"] = {
            "value": min(ratios), "met": min(ratios) >= TARGET_DO_MPC_RATIO}
    return out


def targets_sentence(results: dict) -> str:
    """One sentence on the issue's planner targets: which are met and which not."""
    hard = {r["horizon_label"]: r for r in results["rows"] if r["state"] == "edge-towards"}
    met, missed = [], []
    for label, limit in TARGETS_MS.items():
        if label in hard:
            ms = hard[label]["setnmpc_ms"]
            (met if ms <= limit else missed).append(f"{label} {ms:.1f} ms (target {limit:g})")
    if "N = 6" in hard:
        six = hard["N = 6"]
        frac = six["nodes_evaluated"] / six["tree_size"]
        best = six["nodes_evaluated_optimal_incumbent"] / six["tree_size"]
        text = (f"N = 6 evaluates {100 * frac:.0f} % of the tree (target "
                f"{100 * TARGET_NODE_FRACTION_N6:.0f} %; {100 * best:.0f} % with the optimum "
                "itself as incumbent)")
        (met if frac <= TARGET_NODE_FRACTION_N6 else missed).append(text)
    ratios = {k: r["do_mpc_ms"] / r["setnmpc_ms"] for k, r in hard.items() if r["do_mpc_ms"]}
    if ratios:
        worst = min(ratios, key=ratios.__getitem__)
        text = (f"do-mpc / setnmpc at least {ratios[worst]:.2f} (at {worst}; target "
                f"{TARGET_DO_MPC_RATIO:g} at every horizon)")
        (met if ratios[worst] >= TARGET_DO_MPC_RATIO else missed).append(text)
    return (f"On the hardest fixed state (8 cm from the wall, heading −5°; load average "
            f"{results['load_average']:.1f} on {results['cpus']} cores) the targets met are: "
            f"{'; '.join(met) or 'none'}; not met: {'; '.join(missed) or 'none'}.")


def table(results: dict) -> str:
    """Markdown: per state and horizon, ms per plan, nodes evaluated, do-mpc."""
    lines = ["| state | horizon | tree | evaluated | evaluated, optimum as incumbent | "
             "setnmpc ms | do-mpc ms | do-mpc / setnmpc |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in results["rows"]:
        dompc = r["do_mpc_ms"]
        ratio = f"{dompc / r['setnmpc_ms']:.2f}" if dompc else "–"
        lines.append(f"| {r['state']} | {r['horizon_label']} | {r['tree_size']} | "
                     f"{r['nodes_evaluated']} | {r['nodes_evaluated_optimal_incumbent']} | "
                     f"{r['setnmpc_ms']:.2f} | "
                     f"{'–' if dompc is None else f'{dompc:.2f}'} | {ratio} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer horizons and rounds")
    parser.add_argument("--table", action="store_true", help="print the table only")
    args = parser.parse_args()
    if args.table:
        print(table(json.loads(RESULTS.read_text())))
        return
    from _machine import machine_record
    from bench_planner import _do_mpc_version

    rounds, steps = (1, 5) if args.quick else (3, 10)
    rows = bench(rounds, steps, args.quick)
    results = {**machine_record(), "do_mpc": _do_mpc_version(), "rows": rows}
    results["targets"] = targets(rows)
    results["load_average_end"] = __import__("os").getloadavg()[0]
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(table(results))
    print(json.dumps(results["targets"], indent=2))
    print(f"written {RESULTS}")


if __name__ == "__main__":
    main()
