"""One planning problem, solved with every distance method and both planners.
==========================================================================

The paper's walking robot, 7 cm from the wall and heading 6° towards it, with a
set of possible means 3 cm long along the wall and 5 mm across it: which steering
sequence over the horizon keeps the whole mean set beyond the safety distance? The
discrete max–min planner solves it with the exact distance (the cvxpy/Clarabel
SOCP and the fastest exact method, ``auto``) and with three approximations (centre
distance, bounding ball, sampled boundary); the continuous planner (IPOPT)
searches the whole input box. Every plan is also scored with the exact reward, so
an approximation's error shows: the bounding ball (3 cm) sees a violation that is
not there and steers away; the centre distance ignores the set. The first ``socp``
time includes cvxpy's compile.

Run ``python examples/plan_once.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import setnmpc as sn
from formulations.scenarios import paper_scenario
from solvers import ContinuousPlanner, DiscreteMaxMinPlanner
from solvers.distance import distance_function


def main(argv: list[str] | None = None) -> list[dict[str, object]]:
    """Solve the problem with each planner; print and return one row per planner."""
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for plan_once.png")
    parser.add_argument("--quick", action="store_true", help="horizon 2 instead of 3")
    args = parser.parse_args(argv)

    scenario = paper_scenario()
    horizon = 2 if args.quick else 3
    problem = scenario.problem(horizon=horizon)
    heading = np.deg2rad(-6.0)
    state = sn.GaussianSet(sn.Ellipsoid([0.0, 0.07, heading], np.diag([0.03**2, 0.005**2, 0.0])),
                           scenario.initial_set.cov / 4.0)

    planners = {f"discrete / {m}": DiscreteMaxMinPlanner(distance=m)
                for m in ("socp", "auto", "center", "ball", "sampled")}
    planners["continuous (IPOPT)"] = ContinuousPlanner()
    # Scores every plan with the exact distance, whatever distance found it.
    exact = distance_function("auto")
    rows = []
    for name, planner in planners.items():
        t0 = time.perf_counter()
        plan = planner.solve(problem, state)
        seconds = time.perf_counter() - t0
        inputs = np.atleast_1d(np.squeeze(plan.inputs))
        rows.append({"planner": name, "value": float(plan.value),
                     "exact_value": float(problem.evaluate(state, inputs, exact)),
                     "first_input_deg": float(np.rad2deg(inputs[0])),
                     "exact_solves": int(plan.stats.get("exact_solves", 0)),
                     "seconds": seconds, "plan": plan})

    print(f"Robot 7 cm from the wall, heading {np.rad2deg(heading):.0f}°, horizon N = {horizon}")
    print(f"{'planner':<22}{'value':>12}{'exact value':>13}{'u_0 [°]':>9}"
          f"{'distance calls':>16}{'time [s]':>10}")
    for r in rows:
        print(f"{r['planner']:<22}{r['value']:>12.3e}{r['exact_value']:>13.3e}"
              f"{r['first_input_deg']:>9.2f}{r['exact_solves']:>16d}{r['seconds']:>10.3f}")
    if args.out is not None:
        print(f"wrote {_plot(rows, state, scenario, args.out)}")
    return rows


def _plot(rows: list[dict[str, object]], state: sn.GaussianSet, scenario: object,
          out: Path) -> Path:
    """The predicted mean sets of the exact (``auto``) plan and the bounding-ball plan."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from setnmpc.plotting import plot_ellipsoid

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    scale = np.diag([1.0, 100.0])
    shown = {"discrete / auto": ("tab:blue", "-"), "discrete / ball": ("tab:red", "--")}
    for row in rows:
        if row["planner"] not in shown:
            continue
        color, style = shown[row["planner"]]
        for k, s in enumerate(row["plan"].predicted):
            plot_ellipsoid(ax, s.mean_set.project([0, 1]).affine(scale), color=color, ls=style,
                           label=f"{row['planner']} plan" if k == 0 else None)
    ax.axhline(100 * scenario.safety_distance, color="k", ls="--", label="safety distance")
    ax.axhspan(-1.0, 0.0, facecolor="0.85", hatch="///", label="wall")
    ax.set(xlabel="x [m]", ylabel="y [cm] (not to scale)", title="Predicted mean sets of a plan")
    ax.legend(fontsize="small")
    path = out / "plan_once.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


if __name__ == "__main__":
    main()
