"""Planner benchmark: the batched tree search against a per-node implementation.

The walking robot along a wall, ``|U| = 5``, horizons 1–5, exact distances, on a
half-plane wall and on a segment wall. The straightforward implementation walks
the tree depth first and spends one prediction (one CasADi call) and one
one-at-a-time DPP SOCP per node; the batched planner predicts a whole tree level
in one call and scores it in one distance evaluation. Both must return the same
plan. Prints a table and writes ``benchmarks/results/planner.json``.

Run: ``python benchmarks/bench_planner.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import setnmpc as sn
from formulations import HalfPlane, Segment
from formulations.distance import batch_sqrt, distance_socp
from formulations.scenarios import paper_scenario
from solvers import DiscreteMaxMinPlanner

RESULTS = Path(__file__).resolve().parent / "results" / "planner.json"


def per_node_plan(problem, state):
    """Exhaustive depth-first search: one prediction and one DPP SOCP per node."""
    reward = problem.stage_reward
    socp = distance_socp(reward.wall, 1)

    def distance(centers, shapes, wall):
        _, _, sqrts = batch_sqrt(shapes)
        res = socp.solve(centers, sqrts)
        if res.status != "optimal":
            raise RuntimeError(f"SOCP status {res.status}")
        return res.distances

    def score(s, terminal):
        rew = problem.terminal if terminal else reward
        return rew.state_values(s.center[None], s.mean_set.shape[None], s.cov[None],
                                distance)[0]

    best = [-np.inf, None]

    def visit(s, depth, acc, path):
        if depth == problem.horizon:
            if acc > best[0]:
                best[0], best[1] = acc, list(path)
            return
        for i, u in enumerate(problem.inputs):
            child = sn.predict(s, problem.model, u, problem.noise_cov, problem.bias_set,
                               points_per_axis=problem.points_per_axis,
                               jacobian_weight=problem.jacobian_weight)
            visit(child, depth + 1, acc + score(child, depth + 1 == problem.horizon),
                  [*path, i])

    visit(state, 0, score(state, False), [])
    return best[0], best[1]


def timed(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="horizons 1-3 only")
    args = parser.parse_args()
    sc = paper_scenario()
    # Near the wall, heading slightly into it: the safety distance matters.
    state = sn.GaussianSet(sn.Ellipsoid([0.0, 0.08, np.deg2rad(-5)],
                                        np.diag([0.005**2, 0.005**2, np.deg2rad(0.5) ** 2])),
                           np.diag([0.003**2, 0.003**2, np.deg2rad(0.5) ** 2]))
    walls = {"half-plane": HalfPlane([0.0, 1.0], 0.0), "segment": Segment([-1.0, 0.0], [6.0, 0.0])}
    horizons = (1, 2, 3) if args.quick else (1, 2, 3, 4, 5)
    rows = []
    print("| wall | N | per-node [ms] | batched socp [ms] | batched auto [ms] | ratio socp "
          "| ratio auto | same plan |")
    print("|---|---|---|---|---|---|---|---|")
    for wall_name, wall in walls.items():
        for n in horizons:
            base = sc.problem(horizon=n)
            problem = replace(base, stage_reward=replace(base.stage_reward, wall=wall))
            socp_planner = DiscreteMaxMinPlanner(distance="socp", warm_start=False)
            auto_planner = DiscreteMaxMinPlanner(distance="auto", warm_start=False)
            socp_planner.solve(problem, state)  # compile the SOCPs and CasADi maps once
            auto_planner.solve(problem, state)
            reps = 7 if n <= 4 else 5
            t_socp, plan_socp = timed(lambda: socp_planner.solve(problem, state), reps)  # noqa: B023
            t_auto, plan_auto = timed(lambda: auto_planner.solve(problem, state), reps)  # noqa: B023
            t_node, (v_node, seq_node) = timed(lambda: per_node_plan(problem, state),  # noqa: B023
                                               3 if n <= 3 else 1)
            same = (np.isclose(plan_socp.value, v_node, rtol=1e-7)
                    and np.isclose(plan_auto.value, v_node, rtol=1e-7))
            row = {"wall": wall_name, "horizon": n, "per_node_ms": 1e3 * t_node,
                   "batched_socp_ms": 1e3 * t_socp, "batched_auto_ms": 1e3 * t_auto,
                   "ratio_socp": t_node / t_socp, "ratio_auto": t_node / t_auto,
                   "same_value": bool(same),
                   "same_sequence": plan_socp.indices.tolist() == seq_node,
                   "nodes_evaluated_socp": plan_socp.stats["nodes_evaluated"],
                   "exact_solves_socp": plan_socp.stats["exact_solves"],
                   "tree_size": plan_socp.stats["tree_size"]}
            rows.append(row)
            print(f"| {wall_name} | {n} | {row['per_node_ms']:.1f} | {row['batched_socp_ms']:.1f} "
                  f"| {row['batched_auto_ms']:.1f} | {row['ratio_socp']:.0f}× "
                  f"| {row['ratio_auto']:.0f}× | {same} |")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"machine": platform.platform(), "cpus": os.cpu_count(),
                                   "rows": rows}, indent=2))
    print(f"written {RESULTS}")


if __name__ == "__main__":
    main()
