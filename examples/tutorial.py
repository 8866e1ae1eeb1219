"""Tutorial: from a right-hand side to a campaign.
===============================================

The whole toolkit in five steps, on a car keeping its lane (the ``lane`` preset,
``docs/lane.md``): define a model from its continuous-time right-hand side, predict a
set of densities, plan once, run a closed loop, run a small campaign and read its
results with pandas. Each step is a cell of the notebook this page downloads as.

Run ``python examples/tutorial.py [--out DIR] [--quick]``.
"""

# %%
# 1. A model from its right-hand side
# -----------------------------------
# A kinematic bicycle, ``Ẋ = v cos ψ, Ẏ = v sin ψ, ψ̇ = (v/L) tan(δ + d)``, plus
# held Gaussian noise ``w``; ``d`` is an unknown steering offset.
# :meth:`setnmpc.Model.from_ode` discretizes it by RK4 (an SX model, so the
# planner's compiled kernels work as for a hand-written map).

from __future__ import annotations

import argparse
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np

import setnmpc as sn
from formulations.scenarios import lane_scenario
from solvers import DiscreteMaxMinPlanner
from solvers.experiments import ClosedLoopSettings, load_scenario, run_campaign, simulate

parser = argparse.ArgumentParser(description="the setnmpc tutorial")
parser.add_argument("--out", type=Path, default=Path("out/tutorial"), help="output folder")
parser.add_argument("--quick", action="store_true", help="shorter runs")
args, _ = parser.parse_known_args()          # a notebook kernel passes its own arguments
steps = 20 if args.quick else 60

x, u, w, d = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("w", 3), ca.SX.sym("d")
v, wheelbase = 8.0, 2.7
rhs = ca.vertcat(v * ca.cos(x[2]) + w[0], v * ca.sin(x[2]) + w[1],
                 v / wheelbase * ca.tan(u + d) + w[2])
model = sn.Model.from_ode(x, u, w, d, rhs, 0.25, {"lane": ca.vertcat(x[1], x[2])},
                          method="rk4", substeps=4, name="bicycle")
print(model)

# %%
# 2. Predict a set of densities
# -----------------------------
# The lane scenario supplies the noise, the steering-offset bound ``E(0, d_max²)``
# and the initial set. Five predicted steps at 1° of steering: the mean set grows
# with the bounded offset, the covariance with the noise.

scenario = replace(lane_scenario(), model=model)
state = scenario.initial_set
for _ in range(5):
    state = sn.predict(state, model, [np.radians(1.0)], scenario.noise_cov, scenario.bias_set)
print("lateral half-width of the mean set after 5 steps: "
      f"{100 * np.sqrt(state.mean_set.shape[1, 1]):.1f} cm, lateral σ "
      f"{100 * np.sqrt(state.cov[1, 1]):.1f} cm")

# %%
# 3. Plan once
# ------------
# The max–min planner scores every steering sequence over ``N = 3`` steps by the
# worst member of each predicted set (the wall-following reward to the markings).

plan = DiscreteMaxMinPlanner().solve(scenario.problem(), scenario.initial_set)
print(f"planned steering {np.degrees(plan.inputs.ravel()).round(2)}°, value "
      f"{plan.value:.4f}, {plan.stats['nodes_evaluated']} nodes ({plan.stats['path']})")

# %%
# 4. A closed loop
# ----------------
# The set controller on the simulated car: a constant steering offset and a
# lateral sensor whose bias drifts within ±10 cm.

log = simulate(scenario, "sets-of-densities", seed=0, settings=ClosedLoopSettings(steps=steps))
metrics = log.metrics()
print(f"{steps} steps: min distance {100 * metrics['min_distance']:.1f} cm, "
      f"{metrics['violation_steps']} steps below the safety distance")

# %%
# 5. A small campaign, read with pandas
# -------------------------------------
# Two seeds, two controllers, in this process (an executor instead of worker
# processes). ``to_pandas`` needs the ``pandas`` extra.

lane = load_scenario("lane")
lane = replace(lane, settings=replace(lane.settings, steps=steps))
with ThreadPoolExecutor(max_workers=1) as pool:
    result = run_campaign(lane, runs=2, out_dir=args.out / "campaign",
                          controllers=["sets-of-densities", "ekf-margin"], executor=pool,
                          progress=False)
print(result.table())
try:
    frame = result.to_pandas()
except sn.MissingDependencyError as err:
    print(err)
else:
    print(frame.groupby("controller")[["min_distance", "violation_steps"]].mean())
