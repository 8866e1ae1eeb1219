"""The closed loop from Python: three controllers along the wall on one seed.
==========================================================================

The paper's walking robot walks along the wall ``y = 0`` keeping the safety
distance while its steering has a systematic error that jumps at random times.
The three controllers — sets of densities (the paper's method), the
bias-augmented EKF (the paper's baseline) and the EKF with a 3σ margin — see the
same start, bias profile and noise draws. The script prints each run's metrics
and writes the trajectory and distance/bias figures with
:func:`solvers.experiments.plot_closed_loop`.

Run ``python examples/wall_following.py [--out DIR] [--quick] [--seed S] [--steps K]``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from formulations.scenarios import paper_scenario
from solvers.experiments import (
    CONTROLLERS,
    ClosedLoopLog,
    ClosedLoopSettings,
    plot_closed_loop,
    simulate,
)

_SHOWN = (("crash", "crash", "{}"), ("min_distance", "min dist [cm]", "{:.2f}"),
          ("mean_distance", "mean dist [cm]", "{:.2f}"),
          ("violation_steps", "steps < s", "{}"), ("deep_violation_steps", "deep", "{}"),
          ("containment_rate", "contained", "{:.2f}"),
          ("input_variation", "Σ|Δu| [°]", "{:.1f}"),
          ("mean_plan_seconds", "plan [ms]", "{:.1f}"))
_SCALE = {"min_distance": 100.0, "mean_distance": 100.0, "input_variation": 180.0 / math.pi,
          "mean_plan_seconds": 1e3}
"""Metric units (metres, radians, seconds) to the table's (cm, degrees, ms)."""


def main(argv: list[str] | None = None) -> dict[str, ClosedLoopLog]:
    """Simulate every controller, print their metrics, write the figures; returns the logs."""
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/wall_following"),
                        help="folder for the figures")
    parser.add_argument("--quick", action="store_true",
                        help="28 steps (four measurements) instead of 300")
    parser.add_argument("--seed", type=int, default=0, help="seed of the disturbances")
    parser.add_argument("--steps", type=int, default=None, help="control steps")
    args = parser.parse_args(argv)
    steps = args.steps if args.steps is not None else (28 if args.quick else 300)

    scenario = paper_scenario()
    settings = ClosedLoopSettings(steps=steps)
    logs = {name: simulate(scenario, name, seed=args.seed, settings=settings)
            for name in CONTROLLERS}

    print(f"paper scenario, seed {args.seed}, {steps} steps, safety distance "
          f"{100 * scenario.safety_distance:g} cm")
    print(f"{'controller':<19}" + "".join(f"{title:>15}" for _, title, _ in _SHOWN))
    for name, log in logs.items():
        m = log.metrics()
        cells = [fmt.format(_SCALE[key] * m[key] if key in _SCALE else m[key])
                 for key, _, fmt in _SHOWN]
        print(f"{name:<19}" + "".join(f"{c:>15}" for c in cells))
    for path in plot_closed_loop(logs, scenario, args.out):
        print(f"wrote {path}")
    return logs


if __name__ == "__main__":
    main()
