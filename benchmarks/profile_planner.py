"""Where the discrete planner's time goes per evaluated node, on the hardest fixed state.

The state ``edge-towards`` of ``benchmarks/bench_hard_states.py`` (8 cm from the
wall, heading −5°, planned from scratch), ``N = 3, 5, 6``, compiled kernel. Every
part of a plan is timed with the process's CPU clock (``time.process_time``) by
wrapping the planner's methods (exclusive times: a part's time without the parts
it calls):

* **prediction** — the C work of the mapped kernel call that predicts the children
  (axis points, dynamics, fit, sandwiches, outer sum), and the numpy ``eigh`` of
  each parent (``factor``, once per parent, shared by its children);
* **distance** and **reward** — the C work of the closed-form distance and of the
  rest of the reward inside the same kernel call;
* **kernel call overhead** — the rest of that call: CasADi's ``map`` calling the
  external once per row, copies in and out, padded rows (:func:`coarse_size`);
* **bound** — the pruning test (``_cut``, ``_remaining_sup``);
* **bookkeeping** — the planner's numpy work per level (paths, repeats, filters,
  finiteness and ``state_sup`` checks, reshapes);
* **Python** — the rest of the solve (argument checks, path selection, the root,
  the plan), which does not grow with the tree.

Each horizon is profiled twice: with the constant bound ``−s²`` per remaining step,
and with the reward's declared approach rates (:mod:`formulations.reach`), which
cut most of the tree; the second also times the bound's own work.

The kernel call is split into prediction, distance, reward and overhead with the
C time per row of three functions measured in one compiled C loop over the
level's own rows: the kernel, the kernel without its rewards, and the distance
alone. The same loop (``-O2`` as the kernel cache, and ``-O3 -march=native``) is the
**floor**: the same arithmetic with no Python and no CasADi per node. The flop
count is the number of arithmetic instructions of the kernel's expression graph
per child (CasADi's instruction list; transcendental functions counted apart).

Run: ``python benchmarks/profile_planner.py``; writes
``benchmarks/results/planner_profile.json``; ``--table`` prints the markdown table.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import subprocess
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import casadi as ca
import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "planner_profile.json"
HORIZONS = (3, 5, 6)
#: Compiler flags of the floor loops: the kernel cache's, and the vectorizing ones.
FLOOR_FLAGS = {"-O2": ("-O2",), "-O3 -march=native": ("-O3", "-march=native")}
#: Instruction codes that are no arithmetic (inputs, outputs, constants, copies).
_NOT_FLOPS = {ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_PARAMETER, ca.OP_ASSIGN}
_TRANSCENDENTAL = {ca.OP_SIN, ca.OP_COS, ca.OP_TAN, ca.OP_EXP, ca.OP_LOG, ca.OP_POW,
                   ca.OP_ATAN2, ca.OP_ATAN, ca.OP_ASIN, ca.OP_ACOS, ca.OP_CONSTPOW}


class Timers:
    """Exclusive CPU seconds per category of wrapped callables."""

    def __init__(self) -> None:
        self.total: dict[str, float] = defaultdict(float)
        self.stack: list[list[float]] = []
        self.undo: list[tuple[type, str, object]] = []

    def wrap(self, owner: type, name: str, category: str) -> None:
        raw = owner.__dict__[name]
        original = getattr(owner, name)
        timers = self

        def timed(*args: object, **kwargs: object) -> object:
            timers.stack.append([0.0])
            t0 = time.process_time()
            try:
                return original(*args, **kwargs)
            finally:
                spent = time.process_time() - t0
                inner = timers.stack.pop()[0]
                timers.total[category] += spent - inner
                if timers.stack:
                    timers.stack[-1][0] += spent

        self.undo.append((owner, name, raw))
        setattr(owner, name, staticmethod(timed) if isinstance(raw, staticmethod) else timed)

    def restore(self) -> None:
        for owner, name, original in reversed(self.undo):
            setattr(owner, name, original)


def flops(function: ca.Function) -> dict[str, int]:
    """Arithmetic instructions of an SX function (transcendental ones apart)."""
    ops = [function.instruction_id(k) for k in range(function.n_instructions())]
    arith = [op for op in ops if op not in _NOT_FLOPS]
    return {"arithmetic": len(arith),
            "transcendental": sum(op in _TRANSCENDENTAL for op in arith)}


_DRIVER = r"""
#include "{source}"
int loop(int rows, const double** base, const long* stride_in, int n_in,
         double** out, const long* stride_out, int n_out, const double** arg,
         double** res, long long* iw, double* w) {{
  for (int b = 0; b < rows; ++b) {{
    for (int i = 0; i < n_in; ++i) arg[i] = base[i] + b * stride_in[i];
    for (int j = 0; j < n_out; ++j) res[j] = out[j] + b * stride_out[j];
    if ({name}(arg, res, iw, w, 0)) return 1;
  }}
  return 0;
}}
"""


class CLoop:
    """``function`` generated to C and called in one C loop over contiguous rows."""

    def __init__(self, function: ca.Function, flags: tuple[str, ...], tmp: str) -> None:
        self.function = function
        name = function.name()
        tag = "_".join(f.strip("-").replace("=", "") for f in flags)
        source = f"{name}_{tag}.c"
        gen = ca.CodeGenerator(source, {"with_header": False})
        gen.add(function)
        gen.generate(tmp + os.sep)
        driver = os.path.join(tmp, f"loop_{name}_{tag}.c")
        Path(driver).write_text(_DRIVER.format(source=source, name=name))
        lib = os.path.join(tmp, f"loop_{name}_{tag}.so")
        subprocess.run(["cc", *flags, "-fPIC", "-shared", "-o", lib, driver, "-lm"],
                       check=True, cwd=tmp)
        self.lib = ctypes.CDLL(lib)
        self.work = (np.zeros(max(function.sz_arg(), 1), dtype=np.uintp),
                     np.zeros(max(function.sz_res(), 1), dtype=np.uintp),
                     np.zeros(max(function.sz_iw(), 1), dtype=np.int64),
                     np.zeros(max(function.sz_w(), 1)))

    def __call__(self, rows: list[np.ndarray], repeats: int = 1
                 ) -> tuple[list[np.ndarray], float]:
        """Outputs ``(B, numel)`` and the median CPU seconds of a call (1-D inputs shared)."""
        fun = self.function
        size = max(len(r) for r in rows if r.ndim == 2)
        ins = [np.ascontiguousarray(r, dtype=float) for r in rows]
        outs = [np.empty((size, fun.numel_out(j))) for j in range(fun.n_out())]
        ptr = ctypes.POINTER(ctypes.c_double)
        base = (ptr * len(ins))(*[r.ctypes.data_as(ptr) for r in ins])
        stride_in = (ctypes.c_long * len(ins))(*[r.shape[1] if r.ndim == 2 else 0 for r in ins])
        obase = (ptr * len(outs))(*[o.ctypes.data_as(ptr) for o in outs])
        stride_out = (ctypes.c_long * len(outs))(*[o.shape[1] for o in outs])
        arg, res, iw, w = self.work
        args = (size, base, stride_in, len(ins), obase, stride_out, len(outs),
                arg.ctypes.data_as(ctypes.c_void_p), res.ctypes.data_as(ctypes.c_void_p),
                iw.ctypes.data_as(ctypes.c_void_p), w.ctypes.data_as(ptr))
        self.lib.loop(*args)  # warm
        times = []
        for _ in range(repeats):
            c0 = time.process_time()
            if self.lib.loop(*args):
                raise RuntimeError(f"{fun.name()} failed in the C loop")
            times.append(time.process_time() - c0)
        return outs, float(np.median(times))


def _subset(function: ca.Function, outputs: list[str], name: str) -> ca.Function:
    """``function`` with only ``outputs`` (the graph pruned to what they need)."""
    sx = function.sx_in()
    got = function.call(dict(zip(function.name_in(), sx, strict=True)))
    return ca.Function(name, sx, [got[o] for o in outputs], list(function.name_in()), outputs)


def _distance_function(problem: object, n: int) -> ca.Function:
    """The reward's closed-form distance of one set (the part of the reward it needs)."""
    from formulations import symbolic_rewards as sym

    reward = problem.stage_reward  # type: ignore[attr-defined]
    c, x = ca.SX.sym("c", n), ca.SX.sym("X", n * n)
    idx = reward.position_indices
    d = sym.wall_distance(sym.select(c, idx), sym.select(ca.reshape(x, n, n), idx), reward.wall)
    return ca.Function("setnmpc_distance", [c, x], [d], ["c", "X"], ["d"])


def hard_problem(horizon: int, approach: bool) -> object:
    """The paper's problem at ``horizon``, with the robot's declared approach rates or not."""
    from dataclasses import replace

    from formulations.scenarios import paper_scenario

    sc = paper_scenario()
    problem = sc.problem(horizon=horizon)
    if not approach:
        return problem
    return replace(problem, stage_reward=replace(problem.stage_reward,
                                                 approach=sc.approach()))


def profile(horizon: int, rounds: int, approach: bool = False) -> tuple[dict, dict]:
    """Exclusive CPU time per category of ``rounds`` plans, and the largest kernel batch."""
    from bench_hard_states import states

    import solvers.planning._discrete as disc
    import solvers.planning._level_kernel as lk
    from setnmpc.prediction.kernel_map import MappedKernel
    from solvers.planning._reach import ApproachBounds

    problem = hard_problem(horizon, approach)
    state = states()["edge-towards"]
    planner = disc.DiscreteMaxMinPlanner(kernel="compiled")
    plan = planner.solve(problem, state)  # compile, maps, caches
    kernel = lk.level_kernel(problem, compile="force")
    plain = []
    for _ in range(rounds):
        planner.reset()
        c0 = time.process_time()
        planner.solve(problem, state)
        plain.append(time.process_time() - c0)
    batches: list[list[np.ndarray]] = []
    mapped_call = MappedKernel.__call__
    predict = kernel._predict.kernel

    def capture(self: MappedKernel, rows: list[np.ndarray], shared: tuple = ()
                ) -> list[np.ndarray]:
        if self is predict:
            batches.append([np.array(r) for r in (*rows, *shared)])
        return mapped_call(self, rows, shared)

    MappedKernel.__call__ = capture  # type: ignore[method-assign]
    timers = Timers()
    wrapped = [(disc.DiscreteMaxMinPlanner, "_expand", "bookkeeping"),
               (disc.DiscreteMaxMinPlanner, "_first_step", "bookkeeping"),
               (disc.DiscreteMaxMinPlanner, "_held_step", "bookkeeping"),
               (disc.DiscreteMaxMinPlanner, "_kernel_result", "bookkeeping"),
               (disc.DiscreteMaxMinPlanner, "_score", "bookkeeping"),
               (disc.DiscreteMaxMinPlanner, "_cut", "bound"),
               (disc.DiscreteMaxMinPlanner, "_remaining_sup", "bound"),
               (ApproachBounds, "states", "bound"),
               (ApproachBounds, "check", "bound"),
               (ApproachBounds, "remaining", "bound"),
               (disc.DiscreteMaxMinPlanner, "_promise", "bound"),
               (lk.LevelKernel, "_rows", "bookkeeping"),
               (lk.LevelKernel, "_finish", "bookkeeping"),
               (lk.LevelKernel, "factor", "prediction: parent factorization (numpy eigh)"),
               (MappedKernel, "__call__", "kernel call")]
    for owner, name, category in wrapped:
        timers.wrap(owner, name, category)
    total = 0.0
    try:
        for _ in range(rounds):
            planner.reset()
            c0 = time.process_time()
            plan = planner.solve(problem, state)
            total += time.process_time() - c0
    finally:
        timers.restore()
        MappedKernel.__call__ = mapped_call  # type: ignore[method-assign]
    parts = {k: v / rounds for k, v in timers.total.items()}
    parts["Python"] = total / rounds - sum(parts.values())
    record = {"horizon": horizon, "tree_size": plan.stats["tree_size"],
              "nodes_evaluated": plan.stats["nodes_evaluated"],
              "incumbent_evaluations": plan.stats["incumbent_evaluations"],
              "value": plan.value, "indices": [int(i) for i in plan.indices],
              "cpu_ms": 1e3 * total / rounds, "cpu_ms_uninstrumented": 1e3 * float(
                  np.median(plain)), "load_average": os.getloadavg()[0],
              "kernel_rows": sum(len(b[0]) for b in batches) // rounds, "parts_s": parts,
              "path": plan.stats["path"]}
    return record, {"batches": batches, "kernel": kernel, "problem": problem}


def floor(context: dict, tmp: str, repeats: int) -> dict:
    """C time per child of the kernel, of its prediction alone and of the distance alone."""
    kernel, problem = context["kernel"], context["problem"]
    batch = max(context["batches"], key=lambda b: len(b[0]))
    from solvers.planning._level_kernel import predict_function

    symbolic, _ = predict_function(problem)
    pred_only = _subset(symbolic, ["c_next", "X_next", "C_next"], "setnmpc_predict_only")
    k, n = kernel.k, kernel.n
    shared_from = len(batch) - len(kernel._predict.shared)
    rows, shared = batch[:shared_from], tuple(batch[shared_from:])
    args = [*rows, *(np.ravel(s) for s in shared)]
    parents = len(rows[0])
    mapped = kernel._predict.kernel
    reference = mapped(rows, shared)
    times = []
    for _ in range(repeats):
        c0 = time.process_time()
        mapped(rows, shared)
        times.append(time.process_time() - c0)
    casadi_map = float(np.median(times))
    out: dict = {"parents": parents, "children": parents * k,
                 "casadi_map_us_per_child": 1e6 * casadi_map / (parents * k),
                 "flops_per_child": {key: v / k for key, v in flops(symbolic).items()},
                 "flops_per_child_prediction": {key: v / k for key, v in
                                                flops(pred_only).items()}}
    child_c = reference[0].reshape(-1, n)
    child_x = reference[1].reshape(-1, n * n)
    dist = _distance_function(problem, n)
    out["flops_per_child_distance"] = flops(dist)
    for label, flags in FLOOR_FLAGS.items():
        loops = {"kernel": CLoop(symbolic, flags, tmp), "prediction": CLoop(pred_only, flags, tmp),
                 "distance": CLoop(dist, flags, tmp)}
        got, t_full = loops["kernel"](args, repeats)
        _, t_pred = loops["prediction"](args, repeats)
        _, t_dist = loops["distance"]([child_c, child_x], repeats)
        same = all(np.array_equal(g, r) for g, r in zip(got, reference, strict=True))
        out[label] = {"kernel_us_per_child": 1e6 * t_full / (parents * k),
                      "prediction_us_per_child": 1e6 * t_pred / (parents * k),
                      "distance_us_per_child": 1e6 * t_dist / (parents * k),
                      "bitwise_equal_to_kernel": bool(same)}
    return out


def per_node(record: dict, fl: dict) -> dict[str, float]:
    """Microseconds per evaluated node of each part, the kernel call split by the floor."""
    nodes = record["nodes_evaluated"] + record["incumbent_evaluations"]
    parts = dict(record["parts_s"])
    call = parts.pop("kernel call")
    o2 = fl["-O2"]
    rows = record["kernel_rows"] * (fl["children"] / fl["parents"])
    c_pred = o2["prediction_us_per_child"] * 1e-6 * rows
    c_dist = min(o2["distance_us_per_child"], o2["kernel_us_per_child"]
                 - o2["prediction_us_per_child"]) * 1e-6 * rows
    c_rew = max(o2["kernel_us_per_child"] - o2["prediction_us_per_child"]
                - o2["distance_us_per_child"], 0.0) * 1e-6 * rows
    split = {"prediction: kernel C": c_pred, "distance: kernel C": c_dist,
             "reward: kernel C": c_rew,
             "kernel call overhead (map, copies, padding)": call - c_pred - c_dist - c_rew}
    parts.update(split)
    return {k: 1e6 * v / nodes for k, v in parts.items()}


def table(results: dict) -> str:
    """Markdown: µs per evaluated node of each part, per horizon."""
    rows = results["rows"]
    keys = list(rows[0]["us_per_node"])
    head = " | ".join(f"N = {r['horizon']}, {r.get('bound', 'constant')}" for r in rows)
    lines = [f"| µs per evaluated node | {head} |", "|---|" + "---:|" * len(rows)]
    for key in keys:
        lines.append(f"| {key} | " + " | ".join(f"{r['us_per_node'][key]:.2f}" for r in rows)
                     + " |")
    lines.append("| **total** | " + " | ".join(
        f"**{sum(r['us_per_node'].values()):.2f}**" for r in rows) + " |")
    lines.append("| nodes evaluated (+ incumbent dive) / tree | " + " | ".join(
        f"{r['nodes_evaluated']} (+{r['incumbent_evaluations']}) / {r['tree_size']}"
        for r in rows) + " |")
    lines.append("| CPU ms per plan, instrumented (not) | " + " | ".join(
        f"{r['cpu_ms']:.2f} ({r['cpu_ms_uninstrumented']:.2f})" for r in rows) + " |")
    lines.append("| load average (1 min) | " + " | ".join(
        f"{r['load_average']:.1f}" for r in rows) + " |")
    fl = results["floor"]
    lines.append("")
    lines.append(f"Floor, one C loop over the {fl['children']} children of the largest level "
                 f"(N = {fl['horizon']}), µs per child: " + "; ".join(
                     f"`{label}` kernel {fl[label]['kernel_us_per_child']:.2f} (prediction "
                     f"{fl[label]['prediction_us_per_child']:.2f}, distance "
                     f"{fl[label]['distance_us_per_child']:.3f}; bitwise equal to the "
                     f"kernel: {'yes' if fl[label]['bitwise_equal_to_kernel'] else 'no'})"
                     for label in FLOOR_FLAGS)
                 + f"; the same rows through CasADi's `map`: "
                 f"{fl['casadi_map_us_per_child']:.2f}. Flops per child: "
                 f"{fl['flops_per_child']['arithmetic']:.0f} "
                 f"({fl['flops_per_child']['transcendental']:.0f} transcendental), of which "
                 f"prediction {fl['flops_per_child_prediction']['arithmetic']:.0f}, distance "
                 f"{fl['flops_per_child_distance']['arithmetic']}.")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", action="store_true", help="print the table only")
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    if args.table:
        print(table(json.loads(RESULTS.read_text())))
        return
    from _machine import machine_record

    results: dict = {**machine_record(), "state": "edge-towards", "rows": []}
    contexts = {}
    for approach in (False, True):
        for horizon in HORIZONS:
            record, context = profile(horizon, args.rounds, approach)
            record["bound"] = "declared approach" if approach else "constant"
            contexts.setdefault(horizon, context)
            results["rows"].append(record)
    with tempfile.TemporaryDirectory(prefix="setnmpc-floor-") as tmp:
        fl = floor(contexts[5], tmp, repeats=20)
    fl["horizon"] = 5
    results["floor"] = fl
    for record in results["rows"]:
        record["us_per_node"] = per_node(record, fl)
    results["load_average_end"] = os.getloadavg()[0]
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(table(results))
    print(f"written {RESULTS}")


if __name__ == "__main__":
    main()
