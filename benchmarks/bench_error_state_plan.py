"""One plan over the filter's error states against the paper's planner, in the same run.

On ``adversarial`` (the steering bias a learned ``Constant``) the set filter is driven
100 steps along the truth-feedback reference path (seed 0). Then, alternating the
order from round to round, the compiled tree planner plans from the same filter:

* ``error states``: the problem given the filter's error models (``bias_set`` =
  ``Constant``), from ``planning_state(filter.augmented_state)`` — a 4-state tree,
  the constant at its learned set (``formulations.error_states``);
* ``per step``: the problem given the bias bound as an ``Ellipsoid`` (re-drawn at every
  predicted step), from ``filter.state`` — the paper's 3-state tree.

Each entry is the median CPU time per plan over rounds (``process_time``, ms), the
ratio, and the plans' values. Run: ``python benchmarks/bench_error_state_plan.py
[--quick]``; writes ``benchmarks/results/error_state_plan.json``.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from _machine import rounds_main

from formulations.scenarios import paper_scenario
from formulations.scenarios.reference_path import reference_path
from solvers import DiscreteMaxMinPlanner

RESULTS = Path(__file__).parent / "results" / "error_state_plan.json"
WARM_STEPS = 100


def _warm_filter():
    """The adversarial preset's learned filter after ``WARM_STEPS`` of the reference path."""
    sc = paper_scenario(bias_profile="toward-wall", bias_model="constant",
                        learn_constants=True)
    filt = sc.set_filter(gain="kalman")
    path = reference_path(sc, WARM_STEPS, seed=0)
    period = sc.parameters.measurement_period
    for k in range(WARM_STEPS):
        filt.predict([path.inputs[k]])
        if (k + 1) % period == 0:
            filt.update(path.ranges[k], "ranges")
    return sc, filt


def measure(rounds: int, horizons: tuple[int, ...] = (3, 5)) -> dict:
    """Median CPU milliseconds per plan on both problems, alternated per round."""
    sc, filt = _warm_filter()
    out = {}
    for n in horizons:
        paper = sc.problem(horizon=n, use="set", kappa=3.0)
        carried = replace(paper, bias_set=filt.errors)
        start = carried.error_states.planning_state(filt.augmented_state)  # type: ignore[union-attr]
        calls = {"error states": (carried, start), "per step": (paper, filt.state)}
        planner = DiscreteMaxMinPlanner()
        values = {name: planner.solve(p, s).value for name, (p, s) in calls.items()}  # warm
        times: dict[str, list[float]] = {name: [] for name in calls}
        names = list(calls)
        for r in range(rounds):
            for name in (names if r % 2 == 0 else names[::-1]):
                problem, state = calls[name]
                t0 = time.process_time()
                planner.solve(problem, state)
                times[name].append(1e3 * (time.process_time() - t0))
        med = {name: float(np.median(t)) for name, t in times.items()}
        out[f"N={n}"] = {"error_states_ms": med["error states"], "per_step_ms": med["per step"],
                         "error states / per step": med["error states"] / med["per step"],
                         "error_states_value": values["error states"],
                         "per_step_value": values["per step"]}
    return out


def main() -> None:
    rounds_main(__doc__, measure, RESULTS, 40)


if __name__ == "__main__":
    main()
