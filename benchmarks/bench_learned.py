"""Learned constants against today's structured and ellipsoidal paths, in the same run.

On ``landmark-bias`` three filters are driven 100 steps along the same truth-feedback
reference path (seed 0): ``learned`` (the structured filter with the landmark offsets
``Constant(disc, learn=True)``, combined gain, ``setnmpc.learning``), ``structured``
(the preset: offsets carried) and ``ellipsoid`` (offsets as a new range error per
update). Then, alternating the order of the paths from round to round:

* ``predict``: one prediction followed by reading ``filt.state`` (the learned set is
  computed when it is read; a closed loop reads it every step);
* ``update``: one range update (three ranges) followed by reading ``filt.state``.

Each entry is the median over rounds (``ms``) and the ratios to the ellipsoid path
(the issue's target: learned ≤ 2×). The planner at N = 3, 5 is not timed here: it
plans from ``filt.state`` (today's planning set), the same call on every path.

Run: ``python benchmarks/bench_learned.py [--quick]``; writes
``benchmarks/results/learned.json``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from _machine import rounds_main

from formulations.scenarios import paper_scenario
from formulations.scenarios.reference_path import reference_path
from formulations.scenarios.walking_robot import walking_robot_model
from setnmpc import Constant, Ellipsoid, StructuredSetFilter

RESULTS = Path(__file__).parent / "results" / "learned.json"
WARM_STEPS = 100


def _filter(sc, kind: str):
    if kind != "learned":
        return sc.set_filter()
    par = sc.parameters
    model = walking_robot_model(par.step_size, sc.landmarks, par.symbolic,
                                landmark_parameters=True)
    disc = Ellipsoid(np.zeros(2), par.landmark_offset_bound ** 2 * np.eye(2))
    return StructuredSetFilter(model, sc.initial_set, sc.noise_cov, sc.error_models(),
                               {sc.sensor_name: sc.measurement_noise_cov},
                               parameters=[Constant(disc, learn=True)
                                           for _ in range(len(sc.landmarks))])


def cases(kind: str) -> dict[str, Callable[[], object]]:
    """The timed calls of one path; each restores the filter's state after it."""
    sc = paper_scenario(landmark_offset_bound=0.03,
                        landmark_model="per-update" if kind == "ellipsoid" else "constant")
    path = reference_path(sc, WARM_STEPS, seed=0)
    filt = _filter(sc, kind)
    period = sc.parameters.measurement_period
    for k in range(WARM_STEPS):
        filt.predict([path.inputs[k]])
        if (k + 1) % period == 0:
            filt.update(path.ranges[k], "ranges")
    saved = filt._state
    u = [float(path.inputs[-1])]
    z = path.ranges[-1]

    def predict() -> object:
        filt.predict(u)
        out = filt.state
        filt._state = saved
        return out

    def update() -> object:
        filt.update(z, "ranges")
        out = filt.state
        filt._state = saved
        return out

    return {"predict": predict, "update": update}


def measure(rounds: int) -> dict:
    """Median milliseconds per call of each case on every path, alternated per round."""
    paths = {kind: cases(kind) for kind in ("learned", "structured", "ellipsoid")}
    for calls in paths.values():
        for call in calls.values():
            call()
    times = {p: {c: [] for c in paths[p]} for p in paths}
    names = list(paths)
    for r in range(rounds):
        for name in (names if r % 2 == 0 else names[::-1]):
            for case, call in paths[name].items():
                t0 = time.perf_counter()
                call()
                times[name][case].append(1e3 * (time.perf_counter() - t0))
    out = {}
    for case in paths["learned"]:
        med = {p: float(np.median(times[p][case])) for p in paths}
        out[case] = {**{f"{p}_ms": v for p, v in med.items()},
                     "learned / ellipsoid": med["learned"] / med["ellipsoid"],
                     "structured / ellipsoid": med["structured"] / med["ellipsoid"],
                     "learned / structured": med["learned"] / med["structured"]}
    return out


def main() -> None:
    rounds_main(__doc__, measure, RESULTS, 60)


if __name__ == "__main__":
    main()
