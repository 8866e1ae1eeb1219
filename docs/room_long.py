"""The room beyond its task: 400-step closed loops after the goal is reached.

Writes ``docs/results/room-long.json``: per controller and seed, the goal step, the
crash step (−1 if none), and the half-width of the estimate's position uncertainty
(the largest semi-axis of the mean set's position projection; for the EKFs' point
sets, of their 3σ ellipse) at steps 100, 150, 200 and the run's last step.

Run ``python docs/room_long.py`` (about two minutes).
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np

from solvers.experiments import ClosedLoopSettings, simulate

OUT = Path(__file__).resolve().parent / "results" / "room-long.json"
SEEDS = (0, 7)
CONTROLLERS = ("sets-of-densities", "ekf-offsets")
STEPS = 400
AT = (100, 150, 200)


def _half_width(shape: np.ndarray, cov: np.ndarray, point: bool) -> float:
    block = (9.0 * cov if point else shape)[:2, :2]
    return float(np.sqrt(max(np.linalg.eigvalsh(block).max(), 0.0)))


def main() -> dict:
    """Run every controller and seed, write and return the record."""
    runs = []
    for controller in CONTROLLERS:
        for seed in SEEDS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                log = simulate("room", controller, seed, ClosedLoopSettings(steps=STEPS))
            m = log.metrics()
            point = controller != "sets-of-densities"
            widths = [_half_width(x, c, point) for x, c in zip(log.shapes, log.covs, strict=True)]
            at = {str(k): widths[k] for k in AT if k < len(widths)}
            at["last"] = widths[-1]
            runs.append({"controller": controller, "seed": seed, "steps": m["steps"],
                         "goal_step": m["goal_step"], "crash_step": m["crash_step"],
                         "position_half_width": at})
            print(runs[-1])
    record = {"command": "python docs/room_long.py", "steps": STEPS, "runs": runs}
    OUT.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    return record


if __name__ == "__main__":
    main()
