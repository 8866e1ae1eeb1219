"""The lane beyond its 120-step task: the set controller run long (seed 0).

Run from the repository root::

    python docs/lane_long.py [--steps 1500] [--out docs/results/lane-long.json]

Runs the ``lane`` preset's set controller (the steering offset a learned ``Constant``
the planner carries) and the same with the offset per step (as before learned
constants, ``docs/scenarios/lane-per-step.toml``) on seed 0 for ``--steps`` steps, the
run stopping at a crash as in every campaign. Every 100 steps it records the mean
set's half-width across the lane ``√X_YY``, the heading half-width, ``σ_Y``, the
centre's lateral position, the true distance to the nearer marking and the steering
offset's set (centre ± half-width); per run the crash step, the mean distance over
steps 200 on and the minimum distance. Like the command line it pins the BLAS kernel
(``solvers.experiments._blas``): a long closed loop is chaotic, and a last-bit
difference moves a crash by hundreds of steps.
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import numpy as np

from formulations.scenarios import lane_scenario
from solvers.experiments import ClosedLoopSettings, simulate
from solvers.experiments._blas import blas_kernel, pin_blas_kernel

ROOT = Path(__file__).resolve().parents[1]
#: name -> (scenario overrides, whether the planner carries the error states)
VARIANTS = {"learned Constant offset (the preset)":
            ({"steering_model": "constant", "learn_constants": True}, True),
            "per-step offset (before)": ({}, False)}


def run(overrides: dict, carry: bool, steps: int) -> dict:
    """One long run: the widths every 100 steps and the run's metrics."""
    log = simulate(lane_scenario(**overrides), "sets-of-densities", seed=0,
                   settings=ClosedLoopSettings(steps=steps, plan_error_states=carry))
    metrics = log.metrics()
    every = []
    for k in range(0, len(log.shapes), 100):
        x, c = log.shapes[k], log.covs[k]
        centre, half = log.bias_estimates[k]
        every.append({"step": k, "half_width_y_m": float(np.sqrt(x[1, 1])),
                      "heading_half_width_deg": float(np.degrees(np.sqrt(x[2, 2]))),
                      "sigma_y_m": float(np.sqrt(c[1, 1])),
                      "center_y_m": float(log.centers[k][1]),
                      "true_distance_m": float(log.true_distances[k]),
                      "offset_center_deg": float(np.degrees(centre[0])),
                      "offset_half_width_deg": float(np.degrees(half[0]))})
    late = log.true_distances[200:]
    return {"steps_run": len(log.inputs), "crash_step": int(metrics["crash_step"]),
            "violation_steps": int(metrics["violation_steps"]),
            "min_distance_m": float(metrics["min_distance"]),
            "mean_distance_after_200_m": float(np.mean(late)) if len(late) else None,
            "every_100": every}


def main(argv: list[str] | None = None) -> dict:
    """Run both variants and write them (with the command and commit) to ``--out``."""
    pin_blas_kernel()  # the kernel of the command line, so the runs are the CLI's
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--out", default=str(ROOT / "docs" / "results" / "lane-long.json"))
    args = parser.parse_args(argv)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True, check=False).stdout.strip()
    result = {"command": f"python docs/lane_long.py --steps {args.steps}", "commit": commit,
              "blas_kernel": blas_kernel(), "seed": 0, "variants": {name: run(o, c, args.steps)
                                      for name, (o, c) in VARIANTS.items()}}
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    for name, v in result["variants"].items():
        print(name, {k: v[k] for k in ("steps_run", "crash_step", "min_distance_m",
                                       "mean_distance_after_200_m")})
    return result


if __name__ == "__main__":
    main()
