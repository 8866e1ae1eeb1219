"""A continuous-time model: a car keeping its lane, from ``Model.from_ode`` to pandas.
===================================================================================

A kinematic bicycle at constant speed ``v`` with wheelbase ``L``, written the way a
control engineer writes it — as a right-hand side

    Ẋ = v cos ψ,   Ẏ = v sin ψ,   ψ̇ = (v / L) tan(δ + d)   (+ w),

with ``d`` an unknown steering offset — and discretized by
:meth:`setnmpc.Model.from_ode` (RK4, 4 substeps over ``Δt = 0.25 s``). The script
checks one step of the model against ``scipy.integrate.solve_ivp``, then runs the
``lane`` preset (:func:`formulations.scenarios.lane_scenario`: the lane markings as
walls, a drifting lateral sensor bias; ``docs/lane.md``) with the set controller and
the EKF with a 3σ margin on one seed, prints the runs' metrics, turns one log into
a ``pandas.DataFrame`` with :meth:`~solvers.experiments.ClosedLoopLog.to_pandas` and
writes the figures.

Run ``python examples/lane_keeping.py [--out DIR] [--quick] [--seed S]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

import setnmpc as sn
from formulations.scenarios import lane_scenario
from solvers.experiments import ClosedLoopLog, ClosedLoopSettings, plot_closed_loop, simulate

SPEED, WHEELBASE, DT = 8.0, 2.7, 0.25
"""``v`` [m/s], ``L`` [m], ``Δt`` [s] (those of the ``lane`` preset)."""


def bicycle() -> sn.Model:
    """The kinematic bicycle from its right-hand side, RK4 with 4 substeps."""
    x, u, w, d = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("w", 3), ca.SX.sym("d")
    rhs = ca.vertcat(SPEED * ca.cos(x[2]) + w[0], SPEED * ca.sin(x[2]) + w[1],
                     SPEED / WHEELBASE * ca.tan(u + d) + w[2])
    return sn.Model.from_ode(x, u, w, d, rhs, DT, {"lane": ca.vertcat(x[1], x[2])},
                             method="rk4", substeps=4, name="bicycle")


def main(argv: list[str] | None = None) -> dict[str, ClosedLoopLog]:
    """Check the model, run two controllers, print metrics and a table; returns the logs."""
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/lane_keeping"),
                        help="folder for the figures")
    parser.add_argument("--quick", action="store_true", help="40 steps instead of 120")
    parser.add_argument("--seed", type=int, default=0, help="seed of the disturbances")
    args = parser.parse_args(argv)

    model = bicycle()
    x0, steer, offset = np.array([0.0, -0.3, 0.02]), np.radians(1.0), np.radians(0.5)
    ours = model.step(x0, [steer], None, [offset])
    exact = solve_ivp(lambda t, s: [SPEED * np.cos(s[2]), SPEED * np.sin(s[2]),
                                    SPEED / WHEELBASE * np.tan(steer + offset)],
                      (0.0, DT), x0, rtol=1e-12, atol=1e-12).y[:, -1]
    print(f"{model!r}: one step differs from solve_ivp by "
          f"{np.abs(ours - exact).max():.1e} (RK4, 4 substeps)")

    scenario = lane_scenario()
    settings = ClosedLoopSettings(steps=40 if args.quick else 120)
    logs = {name: simulate(scenario, name, seed=args.seed, settings=settings)
            for name in ("sets-of-densities", "ekf-margin")}
    for name, log in logs.items():
        m = log.metrics()
        print(f"{name:<18} min distance {100 * m['min_distance']:6.2f} cm, mean "
              f"{100 * m['mean_distance']:6.2f} cm, {m['violation_steps']} steps below s")
    try:
        frame = logs["sets-of-densities"].to_pandas()
    except sn.MissingDependencyError as err:
        print(err)
    else:
        print(frame[["state_1", "center_1", "half_width_1", "true_distance"]].tail())
    for path in plot_closed_loop(logs, scenario, args.out):
        print(f"wrote {path}")
    return logs


if __name__ == "__main__":
    main()
