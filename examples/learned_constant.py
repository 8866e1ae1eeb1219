"""A constant error learned by the filter and carried by the planner.
===================================================================

The paper's walking robot with a steering bias that is constant over the run (here
at the end of its bound that turns it towards the wall). The structured filter
carries the bias as a ``Constant`` and, with ``learn=True``, learns it from the
ranges into a set that holds the truth at a stated confidence; the planner, given
the filter's error models instead of one bias ellipsoid, predicts the bias as an
error state: it keeps its learned set through the horizon instead of re-entering at
its full bound at every predicted step.

The script runs the set controller in closed loop (the plant's bias constant at
``−d_max``) with the planner over the error states, prints the learned set of the bias
every 50 steps from the log, then plans once from the final estimate both ways and
prints the predicted heading half-width at the horizon.

Run ``python examples/learned_constant.py [--quick]``.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from formulations.scenarios import paper_scenario
from solvers import DiscreteMaxMinPlanner
from solvers.experiments import ClosedLoopSettings, make_controller, simulate


def main(argv: list[str] | None = None) -> dict[str, float]:
    """Learn the bias, plan once both ways; print and return the widths."""
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--quick", action="store_true", help="100 steps instead of 300")
    args = parser.parse_args(argv)
    steps = 100 if args.quick else 300

    sc = paper_scenario(bias_model="constant", bias_profile="toward-wall",
                        learn_constants=True)
    settings = ClosedLoopSettings(steps=steps, filter_gain="kalman", set_kappa=3.0,
                                  plan_error_states=True)
    controller = make_controller("sets-of-densities", sc, settings)
    log = simulate(sc, controller, seed=0, settings=settings)
    bound = np.rad2deg(sc.parameters.bias_bound)
    for k in range(49, steps, 50):
        (center,), (half,) = log.bias_estimates[k + 1]
        print(f"step {k + 1:3d}: bias in {np.rad2deg(center):+.3f}° ± {np.rad2deg(half):.3f}° "
              f"(bound ±{bound:.3f}°, truth {np.rad2deg(log.true_bias[k][0]):+.3f}°), "
              f"distance to the wall {100 * log.true_distances[k + 1]:.1f} cm")
    filt = controller.estimator.filter                  # the StructuredSetFilter

    horizon = 5
    paper = sc.problem(horizon=horizon, kappa=3.0)      # the bias re-drawn every step
    carried = replace(paper, bias_set=filt.errors)      # the bias as an error state
    start = carried.error_states.planning_state(filt.augmented_state)
    planner = DiscreteMaxMinPlanner()
    out = {}
    for name, problem, state in (("re-drawn per step", paper, filt.state),
                                 ("carried, learned", carried, start)):
        plan = planner.solve(problem, state)
        last = plan.predicted[-1].mean_set
        out[name] = float(np.rad2deg(np.sqrt(last.shape[2, 2])))
        print(f"{name:18s}: {problem.model.nx} planning states, first input "
              f"{np.rad2deg(plan.inputs[0]).item():+.1f}°, heading half-width at "
              f"N = {horizon}: {out[name]:.3f}°")
    return out


if __name__ == "__main__":
    main()
