r"""The continuous planner for any reward that states itself symbolically.

:class:`solvers.ContinuousPlanner` has a dedicated NLP for the wall-following reward
(``solvers/planning/_continuous_nlp.py``: robust distance constraints, smoothed heading
term). Every other reward that gives :meth:`formulations.SetReward.symbolic`
(a CasADi expression of ``c, X, C``) is maximised here with the same zero-order
scheme: the centres are symbolic in the inputs,

    c_{i+1} = a(c_i, u_i, 0, d̂) + o_i,      o_i = c̄_{i+1} − a(c̄_i, ū_i, 0, d̂),

the shapes ``X_i`` and covariances ``C_i`` are parameters frozen at the
linearization ``(c̄, ū)``, and the NLP maximises ``Σ_{i=1}^{N} r_i(c_i, X_i, C_i) +
Σ_i q(u_i)`` over the box (``S_0`` does not depend on the inputs). After each
IPOPT solve the prediction is re-linearized along the new inputs. Every candidate
is scored with :meth:`PlanningProblem.evaluate`, and the best true value wins.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from formulations.planning import PlanningProblem
from formulations.reward_forms import symbolic_form, symbolic_input_form
from formulations.symbolic_rewards import NotSymbolic
from setnmpc import GaussianSet
from setnmpc.cache import Cache

from ._continuous_nlp import expanded_dynamics

#: Built NLPs kept per process (least recently used are dropped).
CACHE_SIZE = 8

_CACHE: Cache[SymbolicNLP] = Cache("symbolic-reward NLPs", CACHE_SIZE)


@dataclass
class SymbolicNLP:
    """An IPOPT solver over the inputs with the frozen sets as parameters."""

    solver: ca.Function


def check_symbolic(problem: PlanningProblem) -> None:
    """Raise :class:`NotSymbolic` unless both rewards state themselves symbolically
    (through ``symbolic_form``, which refuses a form inherited past an override)."""
    n = problem.model.nx
    c, x, cov = ca.SX.sym("c", n), ca.SX.sym("X", n, n), ca.SX.sym("C", n, n)
    t = ca.SX.sym("t")
    for reward in (problem.stage_reward, problem.terminal):
        symbolic_form(reward, c, x, cov, t)
        symbolic_input_form(reward, ca.SX.sym("u", problem.model.nu))


def build(problem: PlanningProblem, options: dict) -> SymbolicNLP:
    """The NLP of the module docstring for ``problem``."""
    model = problem.model
    n, nu, horizon = model.nx, model.nu, problem.horizon
    dynamics, sym = expanded_dynamics(model)
    decisions = len(problem.block_lengths)
    u_all = sym.sym("u", decisions * nu)  # one input per block (move blocking)
    block_of = np.repeat(np.arange(decisions), problem.block_lengths)
    c0, d_hat = sym.sym("c0", n), sym.sym("d_hat", model.nd)
    offsets = sym.sym("offsets", horizon * n)
    frozen = sym.sym("frozen", horizon * 2 * n * n)
    # the plant's step of S_0, a parameter (one NLP for every closed-loop step); only
    # for rewards that change with time, so other NLPs are what they were
    clock = [sym.sym("t0", 1)] if problem.time_varying else []
    c = c0
    total: ca.SX | int = 0
    for i in range(horizon):
        u_i = u_all[int(block_of[i]) * nu:(int(block_of[i]) + 1) * nu]
        c = dynamics(x=c, u=u_i, w=ca.DM.zeros(model.nw), d=d_hat)["x_next"] \
            + offsets[i * n:(i + 1) * n]
        block = frozen[i * 2 * n * n:(i + 1) * 2 * n * n]
        x_i, cov_i = ca.reshape(block[:n * n], n, n), ca.reshape(block[n * n:], n, n)
        reward = problem.terminal if i == horizon - 1 else problem.stage_reward
        when = clock[0] + (i + 1) if clock else None
        total += symbolic_form(reward, c, x_i, cov_i, when) \
            + symbolic_input_form(problem.stage_reward, u_i)
    params = ca.vertcat(c0, d_hat, offsets, frozen, *clock)
    solver = ca.nlpsol("symbolic_reward", "ipopt", {"x": u_all, "p": params, "f": -total},
                       options)
    return SymbolicNLP(solver)


def cached(problem: PlanningProblem, options: dict) -> tuple[SymbolicNLP, bool]:
    """The built NLP for ``problem``'s structure and whether it came from the cache."""
    key = (id(problem.model.dynamics_function), problem.horizon, problem.block_lengths,
           repr(problem.stage_reward),
           repr(problem.terminal), repr(sorted(options.items())))
    owner = problem.model.dynamics_function
    hit, item = _CACHE.get(key, owner)
    if hit and item is not None:
        return item, True
    built = build(problem, options)
    _CACHE.put(key, built, owner)
    return built, False


def parameters(problem: PlanningProblem, state_set: GaussianSet, u: np.ndarray) -> np.ndarray:
    """The NLP's parameters at the linearization along ``u`` (shape ``(N, nu)``)."""
    sets = problem.predict_sequence(state_set, u)
    c = np.array([s.center for s in sets])
    d_hat = problem.bias_set.center
    nominal = problem.model.step_batch(c[:-1], u, None, d_hat)
    frozen = [np.concatenate([s.mean_set.shape.ravel(order="F"), s.cov.ravel(order="F")])
              for s in sets[1:]]
    clock = [np.array([float(problem.time)])] if problem.time_varying else []
    return np.concatenate([c[0], d_hat, (c[1:] - nominal).ravel(), *frozen, *clock])


def maximise(problem: PlanningProblem, state_set: GaussianSet, start: np.ndarray,
             evaluate: Callable[[np.ndarray], float], options: dict, relinearize: bool,
             max_solves: int, input_tol: float) -> dict:
    """Zero-order re-linearized IPOPT solves from ``start``; the best candidate by true value.

    Returns a dict with ``inputs``, ``value``, ``status`` and the statistics
    ``ipopt_iterations``, ``relinearizations``, ``ipopt_status``, ``ipopt_success``,
    ``used_warm_start``, ``warm_start_value``, ``nlp_value``, ``nlp_cached``.
    """
    built, was_cached = cached(problem, options)
    lo, hi = problem.input_bounds  # type: ignore[misc]
    starts = list(problem.block_starts)
    lbx, ubx = np.tile(lo, len(starts)), np.tile(hi, len(starts))
    best_u = u = start
    best = warm = evaluate(start)
    used_warm, value, iterations, solves, settled = True, -np.inf, 0, 0, False
    info: dict = {}
    for _ in range(max_solves if relinearize else 1):
        params = parameters(problem, state_set, u)
        try:
            res = built.solver(x0=u[starts].ravel(), p=params, lbx=lbx, ubx=ubx)
            info = built.solver.stats()
        except RuntimeError as err:
            info = {"success": False, "return_status": f"error: {err}"}
        solves += 1
        iterations += int(info.get("iter_count", 0))
        if not info.get("success", False):
            break
        u_new = problem.held_sequence(np.clip(np.asarray(res["x"]).reshape(len(starts), -1),
                                              lo, hi))
        value = evaluate(u_new)
        if value >= best:
            best_u, best, used_warm = u_new, value, False
        settled = float(np.max(np.abs(u_new - u))) < input_tol
        u = u_new
        if settled:
            break
    success = bool(info.get("success", False))
    status = str(info.get("return_status", "unknown"))
    if not success:
        plan_status = f"not_converged: {status}"
    elif relinearize and not settled:
        plan_status = "not_converged: relinearization limit"
    else:
        plan_status = "locally_optimal"
    return {"inputs": best_u, "value": best, "status": plan_status,
            "ipopt_iterations": iterations, "relinearizations": solves,
            "ipopt_status": status, "ipopt_success": success, "used_warm_start": used_warm,
            "warm_start_value": warm, "nlp_value": value, "nlp_cached": was_cached}


__all__ = ["NotSymbolic", "SymbolicNLP", "check_symbolic", "maximise"]
