"""Planner benchmark on fixed states that defeat pruning (issue 25), against do-mpc.

The walking robot along the wall ``y = 0``, ``|U| = 5``, the paper's reward.
Fixed states, each planned from scratch (no warm start from a previous plan):

* ``edge-towards`` — 8 cm from the wall heading −5° (towards it), the hardest
  state of the issue;
* ``safety-towards`` — 5.5 cm, just outside the 5 cm safety distance, heading −10°;
* ``wide`` — a wide set: ±3 cm, ±5° of means around 9 cm, heading 0;
* ``rank-one`` — a structured (singular) set: the means spread along the heading
  only (±6°), 7 cm from the wall.

The reward declares the robot's approach rates (:meth:`WalkingRobot.approach`,
:mod:`formulations.reach`), so the planner bounds each node's subtree by how near
the safety distance its sets can still come (issue 34); ``--constant-bound``
plans without them (the bound ``−s²`` per remaining step, as before).

Horizons ``N = 3 … 8`` (one tree level per step) and blocked horizons of 10 and 15
steps (``blocks = (1, 1, 2, 2, 4)`` and ``(1, 2, 3, 4, 5)``: five levels each).
Per plan: the median CPU and wall-clock time of
:class:`solvers.DiscreteMaxMinPlanner` (compiled kernel), the nodes it
evaluated (with its own first incumbent, the best-first beam dive), and the
nodes it evaluates when handed the optimum itself as warm start — the fewest any
search order can evaluate with the same bounds. do-mpc (robust
multi-stage NMPC of the same task, point states, its own horizon of the same
number of steps, robust horizon 1) is timed in the same run, interleaved round by
round (median ``make_step`` over its own closed loop from the state's centre, CPU
and wall clock). CPU time is the process's: on a machine loaded beyond its cores
the wall clock measures the load more than the planner.

Run: ``python benchmarks/bench_hard_states.py [--quick] [--constant-bound]``; writes
``benchmarks/results/planner_hard.json``; ``--table`` prints the markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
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
#: Issue 34: at least this ratio at ``N = 3 … 6``.
TARGET_DO_MPC_RATIO_34 = 2.0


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


def _plan_times(planner, problem, state, rounds: int
                ) -> tuple[list[float], list[float], object]:
    """Wall-clock and CPU seconds of ``rounds`` plans from scratch, and the last plan."""
    wall, cpu, plan = [], [], None
    for _ in range(rounds):
        planner.reset()
        t0, c0 = time.perf_counter(), time.process_time()
        plan = planner.solve(problem, state)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
    return wall, cpu, plan


def hard_problem(sc: object, horizon: int, blocks: tuple[int, ...] | None,
                 approach: bool) -> object:
    """The scenario's problem, its reward declaring the robot's approach rates or not."""
    from dataclasses import replace

    problem = sc.problem(horizon=horizon, blocks=blocks)  # type: ignore[attr-defined]
    if not approach:
        return problem
    return replace(problem, stage_reward=replace(
        problem.stage_reward, approach=sc.approach()))  # type: ignore[attr-defined]


def bench(rounds: int, steps: int, quick: bool, approach: bool = True) -> list[dict]:
    """One row per (state, horizon), setnmpc and do-mpc interleaved round by round."""
    from bench_planner import do_mpc_controller, do_mpc_loop  # benchmarks/ is on the path

    from formulations.scenarios import paper_scenario
    from solvers import DiscreteMaxMinPlanner

    sc = paper_scenario()
    horizons = HORIZONS[:4] + HORIZONS[6:7] if quick else HORIZONS
    rows = []
    for label, horizon, blocks in horizons:
        problem = hard_problem(sc, horizon, blocks, approach)
        planner = DiscreteMaxMinPlanner(kernel="compiled")
        mpc = do_mpc_controller(sc, horizon)
        big = horizon >= 7 and blocks is None
        n_rounds = 1 if big else rounds
        for name, state in states().items():
            planner.solve(problem, state)  # warm-up: compile, maps, caches
            wall: dict[str, list[float]] = {"setnmpc": [], "do_mpc": []}
            cpu: dict[str, list[float]] = {"setnmpc": [], "do_mpc": []}
            plan = None
            for _ in range(n_rounds):
                times, cpus, plan = _plan_times(planner, problem, state, 1 if big else 3)
                wall["setnmpc"].extend(times)
                cpu["setnmpc"].extend(cpus)
                if mpc is not None:
                    wall["do_mpc"].append(float(np.median(do_mpc_loop(sc, mpc, steps, state))))
                    cpu["do_mpc"].append(float(np.median(
                        do_mpc_loop(sc, mpc, steps, state, clock=time.process_time))))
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
                   "path": plan.stats["path"], "samples": len(wall["setnmpc"])}
            for who in ("setnmpc", "do_mpc"):
                row[f"{who}_ms"] = 1e3 * float(np.median(wall[who])) if wall[who] else None
                row[f"{who}_cpu_ms"] = 1e3 * float(np.median(cpu[who])) if cpu[who] else None
            rows.append(row)
            print(json.dumps(row), flush=True)
    return rows


def _ms(row: dict, who: str, clock: str) -> float | None:
    return row[f"{who}_cpu_ms" if clock == "cpu" else f"{who}_ms"]


def targets(rows: list[dict]) -> dict:
    """Each target of the issue on ``edge-towards``, by CPU and by wall-clock time:
    the measured value and whether it is met."""
    hard = {r["horizon_label"]: r for r in rows if r["state"] == "edge-towards"}
    out = {}
    for clock in ("cpu", "wall"):
        for label, limit in TARGETS_MS.items():
            if label in hard:
                ms = _ms(hard[label], "setnmpc", clock)
                out[f"{label} {clock} ms <= {limit}"] = {"value": ms, "met": ms <= limit}
        ratios = [_ms(r, "do_mpc", clock) / _ms(r, "setnmpc", clock)
                  for r in hard.values() if r["do_mpc_ms"]]
        if ratios:
            out[f"do-mpc / setnmpc {clock} >= {TARGET_DO_MPC_RATIO} at every horizon"] = {
                "value": min(ratios), "met": min(ratios) >= TARGET_DO_MPC_RATIO}
        short = [_ms(r, "do_mpc", clock) / _ms(r, "setnmpc", clock)
                 for r in hard.values() if r["do_mpc_ms"] and r["blocks"] is None
                 and 3 <= r["horizon"] <= 6]
        if short:
            out[f"do-mpc / setnmpc {clock} >= {TARGET_DO_MPC_RATIO_34} at N = 3-6"] = {
                "value": min(short), "met": min(short) >= TARGET_DO_MPC_RATIO_34}
    if "N = 6" in hard:
        frac = hard["N = 6"]["nodes_evaluated"] / hard["N = 6"]["tree_size"]
        out[f"N = 6 nodes evaluated <= {TARGET_NODE_FRACTION_N6:.0%} of the tree"] = {
            "value": frac, "met": frac <= TARGET_NODE_FRACTION_N6}
    return out


def targets_sentence(results: dict) -> str:
    """One sentence on the issue's planner targets: which are met and which not.

    Times are CPU milliseconds of the planning process, the wall clock in brackets:
    on a machine loaded far beyond its cores the wall clock measures the load.
    """
    hard = {r["horizon_label"]: r for r in results["rows"] if r["state"] == "edge-towards"}
    met, missed = [], []
    for label, limit in TARGETS_MS.items():
        if label in hard:
            cpu, wall = _ms(hard[label], "setnmpc", "cpu"), _ms(hard[label], "setnmpc", "wall")
            (met if cpu <= limit else missed).append(
                f"{label} {cpu:.1f} ms ({wall:.1f} ms wall; target {limit:g})")
    if "N = 6" in hard:
        six = hard["N = 6"]
        frac = six["nodes_evaluated"] / six["tree_size"]
        best = six["nodes_evaluated_optimal_incumbent"] / six["tree_size"]
        (met if frac <= TARGET_NODE_FRACTION_N6 else missed).append(
            f"N = 6 evaluates {100 * frac:.0f} % of the tree (target "
            f"{100 * TARGET_NODE_FRACTION_N6:.0f} %; {100 * best:.0f} % with the optimum "
            "itself as incumbent)")
    ratios = {k: _ms(r, "do_mpc", "cpu") / _ms(r, "setnmpc", "cpu")
              for k, r in hard.items() if r["do_mpc_ms"]}
    if ratios:
        worst = min(ratios, key=ratios.__getitem__)
        (met if ratios[worst] >= TARGET_DO_MPC_RATIO else missed).append(
            f"do-mpc / setnmpc CPU time at least {ratios[worst]:.2f} (at {worst}; target "
            f"{TARGET_DO_MPC_RATIO:g} at every horizon)")
        short = {k: v for k, v in ratios.items()
                 if hard[k]["blocks"] is None and 3 <= hard[k]["horizon"] <= 6}
        if short:
            low = min(short, key=short.__getitem__)
            (met if short[low] >= TARGET_DO_MPC_RATIO_34 else missed).append(
                f"do-mpc / setnmpc CPU time at least {short[low]:.2f} at N = 3–6 (at {low}; "
                f"target {TARGET_DO_MPC_RATIO_34:g})")
    return (f"On the hardest fixed state (8 cm from the wall, heading −5°; CPU time of the "
            f"process, wall clock in brackets, load average {results['load_average']:.1f} "
            f"on {results['cpus']} cores) the targets met are: {'; '.join(met) or 'none'}; "
            f"not met: {'; '.join(missed) or 'none'}.")


def table(results: dict) -> str:
    """Markdown: per state and horizon, nodes evaluated, CPU (wall) ms of both planners."""
    lines = ["| state | horizon | tree | evaluated | evaluated, optimum as incumbent | "
             "setnmpc ms CPU (wall) | do-mpc ms CPU (wall) | do-mpc / setnmpc, CPU |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in results["rows"]:
        mine = f"{r['setnmpc_cpu_ms']:.2f} ({r['setnmpc_ms']:.1f})"
        if r["do_mpc_ms"] is None:
            theirs, ratio = "–", "–"
        else:
            theirs = f"{r['do_mpc_cpu_ms']:.2f} ({r['do_mpc_ms']:.1f})"
            ratio = f"{r['do_mpc_cpu_ms'] / r['setnmpc_cpu_ms']:.2f}"
        lines.append(f"| {r['state']} | {r['horizon_label']} | {r['tree_size']} | "
                     f"{r['nodes_evaluated']} | {r['nodes_evaluated_optimal_incumbent']} | "
                     f"{mine} | {theirs} | {ratio} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer horizons and rounds")
    parser.add_argument("--table", action="store_true", help="print the table only")
    parser.add_argument("--constant-bound", action="store_true",
                        help="no declared approach rates (the bound -s^2 per step)")
    args = parser.parse_args()
    if args.table:
        print(table(json.loads(RESULTS.read_text())))
        return
    from _machine import machine_record
    from bench_planner import _do_mpc_version

    rounds, steps = (1, 5) if args.quick else (3, 10)
    from formulations.scenarios import paper_scenario

    approach = not args.constant_bound
    rows = bench(rounds, steps, args.quick, approach)
    results = {**machine_record(), "do_mpc": _do_mpc_version(),
               "approach": repr(paper_scenario().approach()) if approach else None,
               "rows": rows, "load_average_end": os.getloadavg()[0]}
    results["targets"] = targets(rows)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(table(results))
    print(json.dumps(results["targets"], indent=2))
    print(f"written {RESULTS}")


if __name__ == "__main__":
    main()
