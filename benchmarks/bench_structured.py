"""Structured mean sets against the ellipsoid path, in the same run, on ``landmark-bias``.

Both filters are driven 100 steps along the same truth-feedback reference path
(seed 0) to a typical state: the structured filter (landmark offsets as ``Constant``
parameters, a window of 10 exact terms) and the ellipsoidal one (offsets as a new
range error per update). Then, alternating the two paths in every round:

* ``predict``: one filter prediction (the fit over the set's axis points, the exact
  map of every term; the ellipsoid's outer sum);
* ``update``: one range update (three ranges);
* ``plan N=3`` / ``plan N=5``: one ``DiscreteMaxMinPlanner().solve`` from the
  filter's state (a structured set is first bounded by the wall-normal-tight
  ellipsoid, :meth:`~formulations.planning.PlanningProblem.planning_set`).

Each round makes one path's four calls in a row (as a closed-loop step does) and then
the other's, the order alternating between rounds. Each entry is the median over
rounds (``ms``) and the ratio structured / ellipsoid (the issue's target: ≤ 2).

Run: ``python benchmarks/bench_structured.py [--quick]``; writes
``benchmarks/results/structured.json``; ``--table`` prints the docs table from it.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from _machine import machine_record

from formulations.scenarios import paper_scenario
from formulations.scenarios.reference_path import reference_path
from solvers.planning import DiscreteMaxMinPlanner

RESULTS = Path(__file__).parent / "results" / "structured.json"
WARM_STEPS = 100


def warmed_filter(landmark_model: str):
    """The scenario and its filter after :data:`WARM_STEPS` steps of the reference path."""
    sc = paper_scenario(landmark_offset_bound=0.03, landmark_model=landmark_model)
    path = reference_path(sc, WARM_STEPS, seed=0)
    filt = sc.set_filter()
    period = sc.parameters.measurement_period
    for k in range(WARM_STEPS):
        filt.predict([path.inputs[k]])
        if (k + 1) % period == 0:
            filt.update(path.ranges[k], "ranges")
    return sc, filt, path


def cases(landmark_model: str) -> dict[str, Callable[[], object]]:
    """The timed calls of one path; each restores the filter's state after it."""
    sc, filt, path = warmed_filter(landmark_model)
    saved = filt._state
    u = [float(path.inputs[-1])]
    z = path.ranges[-1]

    def predict() -> object:
        out = filt.predict(u)
        filt._state = saved
        return out

    def update() -> object:
        out = filt.update(z, "ranges")
        filt._state = saved
        return out

    planner = DiscreteMaxMinPlanner()
    state = filt.state
    plans = {n: sc.problem(horizon=n) for n in (3, 5)}
    return {"predict": predict, "update": update,
            "plan N=3": lambda: planner.solve(plans[3], state),
            "plan N=5": lambda: planner.solve(plans[5], state)}


def measure(rounds: int) -> dict:
    """Median milliseconds per call of each case on both paths, alternated per round."""
    paths = {"structured": cases("constant"), "ellipsoid": cases("per-update")}
    for calls in paths.values():          # build and compile everything once
        for call in calls.values():
            call()
    times: dict[str, dict[str, list[float]]] = {p: {c: [] for c in paths[p]} for p in paths}
    names = list(paths)
    for r in range(rounds):
        # one path's calls in a row, as a closed-loop step makes them (the filter's and
        # the planner's CasADi maps share the model's cache); the paths alternate which
        # goes first from round to round
        for name in (names if r % 2 == 0 else names[::-1]):
            for case, call in paths[name].items():
                t0 = time.perf_counter()
                call()
                times[name][case].append(1e3 * (time.perf_counter() - t0))
    out = {}
    for case in paths["structured"]:
        s = float(np.median(times["structured"][case]))
        e = float(np.median(times["ellipsoid"][case]))
        out[case] = {"structured_ms": s, "ellipsoid_ms": e, "ratio": s / e}
    return out


def table(record: dict) -> str:
    """The docs table of a results record."""
    lines = ["| call | structured [ms] | ellipsoid [ms] | structured / ellipsoid |",
             "| :--- | ---: | ---: | ---: |"]
    for case, r in record["cases"].items():
        lines.append(f"| {case} | {r['structured_ms']:.2f} | {r['ellipsoid_ms']:.2f} "
                     f"| {r['ratio']:.2f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 rounds instead of 60")
    parser.add_argument("--table", action="store_true", help="print the docs table only")
    args = parser.parse_args()
    if args.table:
        print(table(json.loads(RESULTS.read_text(encoding="utf-8"))))
        return
    rounds = 5 if args.quick else 60
    record = {**machine_record(), "rounds": rounds, "cases": measure(rounds)}
    RESULTS.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print(table(record))
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
