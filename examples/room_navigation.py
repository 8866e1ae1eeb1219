"""Your own navigation problem: a goal, obstacles, one of them moving.
===================================================================

A unicycle defined from its ODE (``Model.from_ode``) in a 4 × 3 m room with a square
and a box that slides across the floor; it must reach a goal while keeping 15 cm
from every wall and obstacle, with a turn-rate error known only to lie within
±0.5°/step. The reward is written, not subclassed: the goal reward of the member
farthest from the goal plus the clearance reward of the worst member, the moving
box measured at the time of every predicted set (``PlanningProblem.time``). The
discrete max–min planner plans from a set of densities; the plan's value equals
``problem.evaluate`` of its inputs, which a brute-force enumeration confirms.
Then the same problem is driven in a closed loop with the ``room`` preset's plant
and filter (``setnmpc run --scenario room`` does it from the command line).

Run ``python examples/room_navigation.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import casadi as ca
import numpy as np

import setnmpc as sn
from formulations import (
    ClearanceReward,
    GoalReward,
    HalfPlane,
    MovingWall,
    PlanningProblem,
    Polygon,
    Walls,
)
from solvers import DiscreteMaxMinPlanner
from solvers.experiments import ClosedLoopSettings, plot_closed_loop, simulate


def unicycle() -> sn.Model:
    """``ẋ = v cos θ + w_x, ẏ = v sin θ + w_y, θ̇ = ω + d + w_θ``, one step of 1 s (RK4)."""
    x, u = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
    w, d = ca.SX.sym("w", 3), ca.SX.sym("d")
    rhs = ca.vertcat(u[0] * ca.cos(x[2]) + w[0], u[0] * ca.sin(x[2]) + w[1], u[1] + d + w[2])
    return sn.Model.from_ode(x, u, w, d, rhs, dt=1.0)


def main(argv: list[str] | None = None) -> dict[str, float]:
    """Plan once from the start, check the plan by enumeration, run a closed loop."""
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for the figures")
    parser.add_argument("--quick", action="store_true", help="a 40-step closed loop")
    args = parser.parse_args(argv)

    model = unicycle()
    room = [HalfPlane([1, 0], 0.0), HalfPlane([-1, 0], -4.0),
            HalfPlane([0, 1], 0.0), HalfPlane([0, -1], -3.0)]
    square = Polygon([(1.2, 0.9), (1.8, 0.9), (1.8, 1.5), (1.2, 1.5)])
    box = MovingWall(Polygon([(2.5, 0.0), (2.9, 0.0), (2.9, 0.4), (2.5, 0.4)]), [0.0, 0.006])
    walls = Walls([*room, square, box])
    reward = GoalReward([3.5, 2.6], weight=0.1) + ClearanceReward(walls, 0.15)
    turns = np.deg2rad([-10.0, -5.0, 0.0, 5.0, 10.0])
    inputs = np.array([(v, om) for v in (0.02, 0.04) for om in turns])
    problem = PlanningProblem(model=model, noise_cov=np.diag([2e-3, 2e-3, 3e-3]) ** 2,
                              bias_set=sn.Ellipsoid([0.0], [[np.deg2rad(0.5) ** 2]]),
                              horizon=2, stage_reward=reward, inputs=inputs)
    start = sn.GaussianSet(sn.Ellipsoid([0.4, 0.4, 0.0], np.diag([4e-4, 4e-4, 0.0])),
                           np.diag([1e-4, 1e-4, 1e-4]))
    problem.check_initial_set(start)  # warns if the start set meets an obstacle

    plan = DiscreteMaxMinPlanner().solve(problem, start)
    values = {seq: problem.evaluate(start, inputs[list(seq)])
              for seq in itertools.product(range(len(inputs)), repeat=problem.horizon)}
    best = max(values.values())
    print(f"plan {np.round(plan.inputs, 3).tolist()}: value {plan.value:.6f}, "
          f"evaluate {problem.evaluate(start, plan.inputs):.6f}, "
          f"enumerated optimum {best:.6f} ({plan.stats['path']})")

    steps = 40 if args.quick else 150
    logs = {name: simulate("room", name, 0, ClosedLoopSettings(steps=steps))
            for name in ("sets-of-densities", "ekf-margin")}
    for name, log in logs.items():
        m = log.metrics()
        goal = "not reached" if m["goal_step"] == -1 else f"reached at k = {m['goal_step']}"
        print(f"{name:18s} goal {goal}, min clearance {100 * m['min_distance']:.1f} cm, "
              f"{m['violation_steps']} steps below 15 cm")
    if args.out is not None:
        from formulations.scenarios import room_scenario

        for path in plot_closed_loop(logs, room_scenario(), args.out):
            print(f"wrote {path}")
    return {"value": float(plan.value), "optimum": float(best)}


if __name__ == "__main__":
    main()
