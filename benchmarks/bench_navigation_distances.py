"""Seconds per plan of the discrete planner at N = 5 among polygons, per distance method.

    python benchmarks/bench_navigation_distances.py [--starts 3] [--horizon 5]
        [--out benchmarks/results/navigation_distances.json]

The problem: the paper's walking robot (five turn rates) to a goal among two convex
polygons (one of them moving) and a half-plane, the reward
``10 · GoalReward + 2 · ClearanceReward`` (``tests/test_moving_walls.py``'s
``sum-moving-polygon``), a tree of 3,905 nodes at N = 5. Every method runs on the
batched numpy path (``kernel="batched"``: the same prediction, the rewards scored by
the method's distances), and ``auto`` also on its default kernel path (the
interpreted kernel scoring with the symbolic edge method; compilation off, as a
first plan would run while the kernel compiles). Best of ``--repeats`` per start;
the ratios to the centre distance are what to read (one machine, one run).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("SETNMPC_COMPILE", "0")

import setnmpc as sn  # after the compile switch
from formulations import (
    ClearanceReward,
    GoalReward,
    HalfPlane,
    MovingWall,
    PlanningProblem,
    Polygon,
)
from formulations.scenarios import paper_scenario
from solvers.planning import DiscreteMaxMinPlanner

METHODS = ("center", "auto", "sampled", "socp")


def problem(horizon: int) -> PlanningProblem:
    """The navigation problem of the module docstring."""
    sc = paper_scenario()
    triangle = MovingWall(Polygon([[0.08, 0.05], [0.12, 0.05], [0.10, 0.09]]), [-0.004, 0.003])
    box = Polygon([[0.02, 0.16], [0.06, 0.16], [0.06, 0.2], [0.02, 0.2]])
    reward = GoalReward((0.3, 0.16), weight=10.0) + 2.0 * ClearanceReward(
        [box, triangle, HalfPlane([0.0, 1.0], 0.0)], 0.03)
    return PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                           horizon=horizon, stage_reward=reward, inputs=sc.inputs, time=2)


def start(seed: int) -> sn.GaussianSet:
    """A start left of the obstacles (as ``tests/test_moving_walls.py``)."""
    rng = np.random.default_rng(seed)
    c = np.array([rng.uniform(0.0, 0.04), rng.uniform(0.09, 0.12), rng.uniform(-0.2, 0.3)])
    f = rng.standard_normal((3, 3)) * np.array([0.006, 0.006, 0.01])
    return sn.GaussianSet(sn.Ellipsoid(c, f @ f.T + 1e-6 * np.eye(3)), np.eye(3) * 1e-5)


def seconds(planner: DiscreteMaxMinPlanner, prob: PlanningProblem, state: sn.GaussianSet,
            repeats: int) -> tuple[float, dict]:
    """Best-of-``repeats`` seconds of one plan (no warm start) and its stats."""
    best, stats = np.inf, {}
    for _ in range(repeats):
        planner.reset()
        t0 = time.perf_counter()
        plan = planner.solve(prob, state)
        best = min(best, time.perf_counter() - t0)
        stats = plan.stats
    return best, stats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=3)
    parser.add_argument("--horizon", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--out", type=Path,
                        default=Path("benchmarks/results/navigation_distances.json"))
    args = parser.parse_args()
    prob = problem(args.horizon)
    runs = [(m, "batched") for m in METHODS] + [("auto", "interpreted")]
    table: dict[str, list[float]] = {f"{m} ({k})": [] for m, k in runs}
    nodes: dict[str, list[int]] = {key: [] for key in table}
    for seed in range(args.starts):
        state = start(seed)
        for method, kernel in runs:
            planner = DiscreteMaxMinPlanner(distance=method, kernel=kernel)
            secs, stats = seconds(planner, prob, state, args.repeats)
            table[f"{method} ({kernel})"].append(secs)
            nodes[f"{method} ({kernel})"].append(int(stats["nodes_evaluated"]))
    centre = np.array(table["center (batched)"])
    out = {"horizon": args.horizon, "starts": args.starts, "repeats": args.repeats,
           "tree_size": int(sum(5**d for d in range(1, args.horizon + 1))),
           "machine": platform.platform(), "python": platform.python_version(),
           "seconds": table, "nodes_evaluated": nodes,
           "ratio_to_center": {k: (np.array(v) / centre).tolist() for k, v in table.items()}}
    print(f"N = {args.horizon}, tree of {out['tree_size']} nodes, {args.starts} starts")
    print(f"{'method (path)':24s} {'seconds per plan':>26s} {'× centre':>16s}")
    for key, secs in table.items():
        ratio = np.array(secs) / centre
        print(f"{key:24s} {min(secs):8.2f} – {max(secs):6.2f} s   {ratio.min():6.1f} – "
              f"{ratio.max():4.1f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
