"""One plan with a model integrated by RK4 against the same model written discrete by hand.

The lane preset's kinematic bicycle, once from ``Model.from_ode`` (RK4, 4 substeps:
16 evaluations of the right-hand side per step) and once as the explicit map a user
would write by hand, ``x⁺ = x + Δt f(x, u, w, d)``. The discrete max–min planner
solves the lane problem from the preset's initial set at ``N = 3`` and ``N = 5``
with each; the script reports the median seconds per plan, the nodes evaluated, the
ratio RK4 / hand and the ratio per evaluated node (the two models predict slightly
different sets, so branch and bound may prune differently), measured in the same run
(both planners compile their kernels first, not timed).

Run from the repository root::

    PYTHONPATH=. python benchmarks/bench_ode.py [--quick]

and it writes ``benchmarks/results/ode.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np

from formulations.scenarios import lane_scenario
from setnmpc import Model
from solvers import DiscreteMaxMinPlanner

RESULTS = Path(__file__).resolve().parent / "results" / "ode.json"


def hand_written(speed: float, wheelbase: float, dt: float) -> Model:
    """The bicycle as one explicit Euler step, written discrete by hand."""
    x, u, w, d = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("w", 3), ca.SX.sym("d")
    rhs = ca.vertcat(speed * ca.cos(x[2]) + w[0], speed * ca.sin(x[2]) + w[1],
                     speed / wheelbase * ca.tan(u + d) + w[2])
    return Model(x, u, w, d, x + dt * rhs, {"lane": ca.vertcat(x[1], x[2])}, name="euler")


def _seconds(planner: DiscreteMaxMinPlanner, problem: object, state: object) -> float:
    t0 = time.perf_counter()
    planner.solve(problem, state)  # type: ignore[arg-type]
    return time.perf_counter() - t0


def measure(rounds: int) -> dict:
    """Per horizon: median seconds per plan of each model, nodes, and the ratios.

    The two models are timed alternately within each round (the same load), and the
    ratio is the median of the rounds' ratios.
    """
    sc = lane_scenario()
    par = sc.parameters
    models = {"rk4": sc.model, "hand": hand_written(par.speed, par.wheelbase, par.dt)}
    out = {}
    for horizon in (3, 5):
        cases = {}
        row: dict[str, float | str] = {}
        for name, model in models.items():
            problem = replace(sc, model=model).problem(horizon=horizon)
            planner = DiscreteMaxMinPlanner()
            plan = planner.solve(problem, sc.initial_set)       # compiles the kernel
            cases[name] = (planner, problem)
            row[f"{name}_path"] = str(plan.stats.get("path"))
            row[f"{name}_nodes"] = int(plan.stats["nodes_evaluated"])  # type: ignore[call-overload]
        times: dict[str, list[float]] = {name: [] for name in cases}
        for _ in range(rounds):
            for name, (planner, problem) in cases.items():
                times[name].append(_seconds(planner, problem, sc.initial_set))
        for name in cases:
            row[f"{name}_seconds"] = float(np.median(times[name]))
        ratio = float(np.median(np.divide(times["rk4"], times["hand"])))
        row["ratio"] = ratio
        # the two models predict different sets, so the branch and bound may prune
        # differently: the cost per evaluated node compares the kernels themselves
        row["ratio_per_node"] = ratio * float(row["hand_nodes"]) / float(row["rk4_nodes"])
        out[f"N={horizon}"] = row
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 rounds instead of 15")
    args = parser.parse_args()
    from _machine import machine_record  # benchmarks/ is on the path of its scripts

    results = {**machine_record(), "plans": measure(3 if args.quick else 15)}
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(json.dumps(results["plans"], indent=2))
    print(f"written {RESULTS}")


if __name__ == "__main__":
    main()
