"""Planner benchmark: setnmpc (compiled / interpreted kernel), numpy, do-mpc, one run.

The walking robot along the wall ``y = 0`` (half-plane), ``|U| = 5``, the paper's
reward (graded penalty, 20° heading cap), horizons 3, 4, 5. Timed side by side,
interleaved round by round, medians reported:

* ``compiled`` / ``interpreted`` — :class:`solvers.DiscreteMaxMinPlanner` with the
  per-level kernel compiled to C or run by CasADi's interpreter;
* ``batched`` — the same planner on the numpy path (``kernel="batched"``);
* ``socp`` — the same planner with the batched SOCP distance (``distance="socp"``,
  one Clarabel solve per tree level), which the exact closed form replaces;
* ``numpy`` — a straightforward numpy implementation of the same tree search,
  written for this robot: one vectorised step per level, the dynamics linearized by
  their Jacobian at the centre (EKF style, not the axis-point fit), the half-plane
  closed form, no pruning;
* ``do-mpc`` (when installed: ``pip install -e ".[bench]"``) — do-mpc's robust
  multi-stage NMPC of the same task with point states: the same horizon, a bias
  scenario tree over ``{−d_max, 0, +d_max}`` (robust horizon 1), inputs in the box
  ``±4°``, the stage cost ``(y² + α√(φ² + ε²))/s²`` and the constraint ``y ≥ s``
  in every scenario; one IPOPT solve per step (median over the steps).

"Closed loop" is a sequence of plans, each from the previous plan's first predicted
set (so the planner's warm start applies) — the same states for every setnmpc
variant and the numpy one; do-mpc runs its own loop from the same start state.
"Cold" is a fresh process: the time from after the imports to the end of the first
plan with the compiled kernel already in the on-disk cache.

Run: ``python benchmarks/bench_planner.py [--quick]``; writes
``benchmarks/results/planner.json``; ``--table`` prints the table of ``docs/speed.md`` from it.
``--hard`` runs ``benchmarks/bench_hard_states.py`` instead: fixed states that
defeat pruning, ``N = 3 … 8`` and blocked horizons of 10 and 15 steps, nodes
evaluated beside the time, do-mpc in the same run (``planner_hard.json``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "planner.json"
ROOT = Path(__file__).resolve().parents[1]
METHODS = ("compiled", "interpreted", "batched", "socp", "numpy", "do-mpc")


def start_state():
    import setnmpc as sn

    # Near the wall, heading slightly into it: the safety distance matters.
    return sn.GaussianSet(sn.Ellipsoid([0.0, 0.08, np.deg2rad(-5)],
                                       np.diag([0.005**2, 0.005**2, np.deg2rad(0.5) ** 2])),
                          np.diag([0.003**2, 0.003**2, np.deg2rad(0.5) ** 2]))


# -- a straightforward numpy implementation ------------------------------------------
def numpy_plan(sc, horizon: int, state) -> tuple[float, list[int]]:
    """Exhaustive level-by-level search, centre-Jacobian prediction, closed-form distance."""
    par = sc.parameters
    step, s, alpha, big = par.step_size, par.safety_distance, par.alpha, par.penalty_value
    cap = np.deg2rad(par.heading_cap_deg)
    inputs = np.asarray(sc.inputs, dtype=float).ravel()
    k = inputs.size
    cw, dd = sc.noise_cov, float(sc.bias_set.shape[0, 0])

    def reward(c, x):
        d = np.maximum(c[:, 1] - np.sqrt(np.maximum(x[:, 1, 1], 0.0)), 0.0)
        dev = np.abs(c[:, 2])
        excess = np.maximum(dev - cap, 0.0)
        bad = (d < s) | (excess > 0)
        d_eff = np.where(bad, big + np.maximum(s - d, 0.0) + excess, d)
        return -(d_eff**2 + alpha * dev)

    c = state.center[None]
    x = state.mean_set.shape[None]
    cov = state.cov[None]
    acc = reward(c, x)
    for _ in range(horizon):
        c, x, cov, acc = (np.repeat(a, k, axis=0) for a in (c, x, cov, acc))
        u = np.tile(inputs, len(c) // k)
        head = c[:, 2] + u
        sin, cos = np.sin(head), np.cos(head)
        a = np.zeros((len(c), 3, 3))
        a[:, 0, 0] = a[:, 1, 1] = a[:, 2, 2] = 1.0
        a[:, 0, 2], a[:, 1, 2] = -step * sin, step * cos
        b_d = a[:, :, 2:3]
        c = np.stack([c[:, 0] + step * cos, c[:, 1] + step * sin, head], axis=1)
        cov = a @ cov @ a.transpose(0, 2, 1) + cw
        x1 = a @ x @ a.transpose(0, 2, 1)
        x2 = dd * (b_d @ b_d.transpose(0, 2, 1))
        t1 = np.sqrt(np.trace(x1, axis1=1, axis2=2))
        t2 = np.sqrt(np.trace(x2, axis1=1, axis2=2))
        p = np.where(t2 > 0, t1 / np.where(t2 > 0, t2, 1.0), 1.0)
        both = (t1 > 0) & (t2 > 0)
        x = (np.where(both, 1 + 1 / np.where(both, p, 1.0), 1.0)[:, None, None] * x1
             + np.where(both, 1 + p, 1.0)[:, None, None] * x2)
        acc = acc + reward(c, x)
    best = int(np.argmax(acc))
    seq = [(best // k**i) % k for i in reversed(range(horizon))]
    return float(acc[best]), seq


# -- do-mpc -------------------------------------------------------------------------
def do_mpc_controller(sc, horizon: int):
    """do-mpc's robust multi-stage MPC of the wall task, or ``None`` if not installed."""
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import do_mpc
    except ImportError:
        return None
    import casadi as ca

    par = sc.parameters
    model = do_mpc.model.Model("discrete")
    pos = model.set_variable("_x", "pos", (3, 1))
    u = model.set_variable("_u", "u")
    d = model.set_variable("_p", "d")
    head = pos[2] + u + d
    model.set_rhs("pos", ca.vertcat(pos[0] + par.step_size * ca.cos(head),
                                    pos[1] + par.step_size * ca.sin(head), head))
    model.setup()
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = horizon
    mpc.settings.t_step = 1.0
    mpc.settings.n_robust = 1
    mpc.settings.store_full_solution = False
    mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes"}
    # Scaled by 1/s² with |φ| smoothed at 1e-3 rad: without the scaling IPOPT needs
    # hundreds of iterations near the constraint (10-50× slower per step).
    cost = (pos[1] ** 2 + par.alpha * ca.sqrt(pos[2] ** 2 + 1e-6)) / par.safety_distance**2
    mpc.set_objective(lterm=cost, mterm=cost)
    mpc.set_rterm(u=0.0)
    umax = float(np.max(np.abs(sc.inputs)))
    mpc.bounds["lower", "_u", "u"] = -umax
    mpc.bounds["upper", "_u", "u"] = umax
    mpc.set_nl_cons("wall", -pos[1], ub=-par.safety_distance)
    dmax = float(np.sqrt(sc.bias_set.shape[0, 0]))
    mpc.set_uncertainty_values(d=np.array([0.0, -dmax, dmax]))
    mpc.setup()
    return mpc


def do_mpc_loop(sc, mpc, steps: int, start=None, clock=time.perf_counter) -> list[float]:
    """Per-step seconds of ``mpc.make_step`` along its own closed loop from the centre
    of ``start`` (default :func:`start_state`), by ``clock`` (wall clock by default)."""
    x = (start_state() if start is None else start).center.reshape(3, 1).copy()
    mpc.reset_history()
    mpc.x0 = x
    mpc.set_initial_guess()
    dmax = float(np.sqrt(sc.bias_set.shape[0, 0]))
    times = []
    for _ in range(steps):
        t0 = clock()
        u = float(np.asarray(mpc.make_step(x)).ravel()[0])
        times.append(clock() - t0)
        head = x[2, 0] + u + 0.5 * dmax
        x = np.array([[x[0, 0] + sc.parameters.step_size * np.cos(head)],
                      [x[1, 0] + sc.parameters.step_size * np.sin(head)], [head]])
    return times


# -- setnmpc --------------------------------------------------------------------------
def loop_states(sc, horizon: int, steps: int):
    """The closed-loop states: each the previous plan's first predicted set."""
    from solvers import DiscreteMaxMinPlanner

    problem = sc.problem(horizon=horizon)
    planner = DiscreteMaxMinPlanner(kernel="compiled")
    states = [start_state()]
    for _ in range(steps - 1):
        states.append(planner.solve(problem, states[-1]).predicted[1])
    return problem, states


def cold_start(horizon: int) -> dict:
    """A fresh process: seconds from after the imports to the end of the first plan."""
    code = (
        "import time\n"
        "t0 = time.perf_counter()\n"
        "import numpy as np\n"
        "from formulations.scenarios import paper_scenario\n"
        "from solvers import DiscreteMaxMinPlanner\n"
        "t1 = time.perf_counter()\n"
        f"sc = paper_scenario(); problem = sc.problem(horizon={horizon})\n"
        "plan = DiscreteMaxMinPlanner(kernel='compiled').solve(problem, sc.initial_set)\n"
        "t2 = time.perf_counter()\n"
        "print(t1 - t0, t2 - t1, plan.stats['path'])\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, env=env)
    runs = [subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                           text=True, env=env).stdout.split() for _ in range(5)]
    return {"import_s": float(np.median([float(r[0]) for r in runs])),
            "first_plan_s": float(np.median([float(r[1]) for r in runs])),
            "path": runs[0][2]}


def bench_horizon(sc, horizon: int, steps: int, rounds: int) -> dict:
    from solvers import DiscreteMaxMinPlanner

    problem, states = loop_states(sc, horizon, steps)
    planners = {m: DiscreteMaxMinPlanner(kernel=m) for m in ("compiled", "interpreted", "batched")}
    planners["socp"] = DiscreteMaxMinPlanner(distance="socp")
    mpc = do_mpc_controller(sc, horizon)
    per: dict[str, list[float]] = {m: [] for m in METHODS}
    for planner in planners.values():  # warm-up: maps and caches
        planner.solve(problem, states[0])
    if mpc is not None:
        do_mpc_loop(sc, mpc, 2)
    batched_states = states if horizon <= 4 else states[:max(3, steps // 8)]
    for _ in range(rounds):
        for name, planner in planners.items():
            planner.reset()
            todo = batched_states if name in ("batched", "socp") else states
            t0 = time.perf_counter()
            plans = [planner.solve(problem, s) for s in todo]
            per[name].append((time.perf_counter() - t0) / len(todo))
            if name == "compiled":
                ref = plans
        t0 = time.perf_counter()
        numpy_plans = [numpy_plan(sc, horizon, s) for s in states]
        per["numpy"].append((time.perf_counter() - t0) / len(states))
        if mpc is not None:
            per["do-mpc"].append(float(np.median(do_mpc_loop(sc, mpc, steps))))
    same = all(list(p.indices) == q[1] for p, q in zip(ref, numpy_plans, strict=True))
    row = {"horizon": horizon, "steps": steps, "rounds": rounds,
           "tree_size": ref[0].stats["tree_size"],
           "nodes_evaluated_mean": float(np.mean([p.stats["nodes_evaluated"] for p in ref])),
           "numpy_same_sequences": bool(same)}
    for name in METHODS:
        row[f"{name}_ms"] = 1e3 * float(np.median(per[name])) if per[name] else None
    row["socp_path"] = planners["socp"].solve(problem, states[0]).stats["path"]
    fixed = DiscreteMaxMinPlanner(kernel="compiled", warm_start=False)
    times = []
    for _ in range(rounds * 5):
        t0 = time.perf_counter()
        fixed.solve(problem, states[0])
        times.append(time.perf_counter() - t0)
    row["compiled_fixed_state_ms"] = 1e3 * float(np.median(times))
    return row


def readme_table(results: dict) -> str:
    """The markdown table of docs/speed.md, rendered from ``planner.json``."""
    def cell(value: float | None, ratio_to: float | None = None) -> str:
        if value is None:
            return "–"
        text = f"{value:.2f}" if value < 10 else f"{value:.1f}"
        if ratio_to:
            text += f" ({value / ratio_to:.1f}×)"
        return text

    rows = results["rows"]
    head = "| ms per plan (ratio to compiled) | " + " | ".join(
        f"N = {r['horizon']}" for r in rows) + " |"
    lines = [head, "|---|" + "---:|" * len(rows)]
    labels = {"compiled": "setnmpc, compiled kernel, closed loop",
              "interpreted": "setnmpc, interpreted kernel, closed loop",
              "batched": "setnmpc, numpy path (`kernel=\"batched\"`), closed loop",
              "socp": "setnmpc, batched SOCP distance (`distance=\"socp\"`), closed loop",
              "numpy": "straightforward numpy implementation (centre Jacobian)",
              "do-mpc": "do-mpc robust multi-stage NMPC, per step"}
    for name, label in labels.items():
        base = None if name == "compiled" else "compiled_ms"
        lines.append(f"| {label} | " + " | ".join(
            cell(r.get(f"{name}_ms"), r[base] if base else None) for r in rows) + " |")
    lines.append("| setnmpc, compiled, fixed state, no warm start | " + " | ".join(
        cell(r["compiled_fixed_state_ms"]) for r in rows) + " |")
    cold = results["cold_start"]
    lines.append("")
    lines.append(f"Cold start, fresh process, kernel cached on disk: first plan "
                 f"{1e3 * cold['first_plan_s']:.0f} ms after the imports "
                 f"({1e3 * cold['import_s']:.0f} ms), path `{cold['path']}`.")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and rounds")
    parser.add_argument("--table", action="store_true", help="print the docs/speed.md table only")
    parser.add_argument("--hard", action="store_true",
                        help="the hard fixed states instead (bench_hard_states.py)")
    args, rest = parser.parse_known_args()
    if args.hard:
        import bench_hard_states

        sys.argv = [sys.argv[0], *rest, *(["--quick"] if args.quick else []),
                    *(["--table"] if args.table else [])]
        bench_hard_states.main()
        return
    if args.table:
        print(readme_table(json.loads(RESULTS.read_text())))
        return
    from formulations.scenarios import paper_scenario

    sc = paper_scenario()
    steps, rounds = (10, 2) if args.quick else (40, 5)
    rows = []
    for horizon in (3, 4, 5):
        rows.append(bench_horizon(sc, horizon, steps, rounds))
        print(json.dumps(rows[-1]))
    from _machine import machine_record  # benchmarks/ is on the path of its scripts

    results = {**machine_record(),
               "do_mpc": _do_mpc_version(), "rows": rows, "cold_start": cold_start(3)}
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(readme_table(results))
    print(f"written {RESULTS}")


def _do_mpc_version() -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("do-mpc")
    except PackageNotFoundError:
        return None


if __name__ == "__main__":
    main()
