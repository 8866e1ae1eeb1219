"""Where the set controller's distance to the lane marking goes: the widths of its estimate.

Run from the repository root::

    python docs/lane_widths.py [--out docs/results/lane-widths.json]

Runs the ``lane`` scenario's set controller on seed 0 (the run of the figures) four
times: as the preset ships it (the steering offset a learned ``Constant`` the planner
carries), with the offset re-drawn per step as before learned constants, and — per
step — with the lateral sensor bias bound ``e_max`` shrunk to 1 mm and with the
steering-offset bound ``d_max`` shrunk to 0.001°. For each it writes the
median over steps 20–120 of the mean set's half-width along the wall normal ``Y``
(``√X_YY``), of the standard deviation ``√C_YY`` and of the heading's half-width
``√X_ψψ``, and the run's mean distance to the marking, so the docs can say which
bound costs how much distance.
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import numpy as np

from formulations.scenarios import lane_scenario
from solvers.experiments import ClosedLoopSettings, simulate

ROOT = Path(__file__).resolve().parents[1]
#: name -> (scenario overrides, whether the planner carries the error states)
VARIANTS = {"learned Constant offset (the preset)":
            ({"steering_model": "constant", "learn_constants": True}, True),
            "per-step offset (before)": ({}, False),
            "per-step, e_max = 1 mm": ({"sensor_bias_bound": 1e-3}, False),
            "per-step, d_max = 0.001°": ({"offset_bound": 1e-3 * np.pi / 180.0}, False)}


def widths() -> dict:
    """Per variant: median half-widths and σ (m, degrees) and the mean distance (m)."""
    out = {}
    for name, (overrides, carry) in VARIANTS.items():
        log = simulate(lane_scenario(**overrides), "sets-of-densities", seed=0,
                       settings=ClosedLoopSettings(steps=120, plan_error_states=carry))
        half = np.sqrt([x[1, 1] for x in log.shapes[20:]])
        sigma = np.sqrt([c[1, 1] for c in log.covs[20:]])
        heading = np.sqrt([x[2, 2] for x in log.shapes[20:]])
        out[name] = {"half_width_m": float(np.median(half)),
                     "sigma_m": float(np.median(sigma)),
                     "heading_half_width_deg": float(np.degrees(np.median(heading))),
                     "mean_distance_m": float(np.mean(log.true_distances[1:])),
                     "violation_steps": int(log.metrics()["violation_steps"])}
    return out


def main(argv: list[str] | None = None) -> dict:
    """Compute the widths and write them (with the command and commit) to ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "results" / "lane-widths.json"))
    args = parser.parse_args(argv)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True, check=False).stdout.strip()
    result = {"command": "python docs/lane_widths.py", "commit": commit, "seed": 0,
              "steps": "median over steps 20-120", "variants": widths()}
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
