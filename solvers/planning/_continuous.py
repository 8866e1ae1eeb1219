r"""The continuous-input planner: the set reward maximised over a box by IPOPT.

Maximises the cumulative set reward of :class:`formulations.PlanningProblem`,

    max_{lo ≤ u_i ≤ hi}  Σ_{i=0}^{N−1} r(S_i) + r_T(S_N),

for the wall-following reward, as a CasADi NLP (``solvers/planning/_continuous_nlp.py``):
the predicted centres are symbolic in the inputs, the safety distance is a robust
constraint, ``|·|`` is smoothed and the shapes and covariances of the predicted
sets are frozen at the previous iterate (a zero-order scheme). After every IPOPT
solve the prediction is re-linearized along the new inputs and the NLP re-solved
until the inputs stop changing.

The NLP is an approximation of the true reward (frozen shapes, smoothing, the
constraint in place of the penalty branch), so every candidate — the warm start
and each NLP solution — is scored with :meth:`PlanningProblem.evaluate`, and the
best by that true value is returned.
"""

from __future__ import annotations

import time
from functools import partial
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from formulations.planning import PlanningProblem
from formulations.rewards import DistanceFunction, WallFollowingReward
from setnmpc import GaussianSet
from setnmpc.errors import InvalidInputError, InvalidTypeError
from setnmpc.validation import as_bool, as_float_array

from ..distance import CountingDistance, distance_function, is_exact
from ._continuous_nlp import (
    BuiltNLP,
    NLPCache,
    auxiliary_guess,
    build_nlp,
    member_vertices,
    stage_parameters,
    wall_members,
)
from ._continuous_symbolic import NotSymbolic, check_symbolic, maximise
from ._discrete import DiscreteMaxMinPlanner, Plan
from ._ipopt_options import check_ipopt_options

_IPOPT_QUIET = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}
#: Search counts the continuous plan sums from its discrete warm start and its own calls.
_SEARCH_COUNTS = ("nodes_evaluated", "nodes_pruned", "incumbent_evaluations", "exact_solves",
                  "approximate_evaluations")


def _positive(value: object, name: str, integer: bool = False, allow_zero: bool = False) -> None:
    kinds = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if not isinstance(value, kinds) or isinstance(value, bool) or not np.isfinite(value) or (
            value < 0 if allow_zero else value <= 0):
        what = "an integer" if integer else "a finite number"
        raise InvalidInputError(f"{name} must be {what} {'>=' if allow_zero else '>'} 0, got "
                                f"{value!r}",
                                argument=name)


class ContinuousPlanner:
    r"""Local maximiser of the set reward over a box of inputs (IPOPT).

    The wall-following reward has a dedicated NLP (robust distance constraints);
    any other reward that states itself symbolically
    (:meth:`formulations.SetReward.symbolic`) is maximised directly
    (``solvers.planning._continuous_symbolic``); ``stats["nlp"]`` says which ran.

    Parameters
    ----------
    max_iterations : int
        IPOPT's ``max_iter`` per solve.
    tol : float
        IPOPT's ``tol`` (on the objective scaled by ``1/(N s²)``).
    relinearize : bool
        Re-linearize the prediction at each new solution and re-solve (zero-order
        scheme, ``u ← u + β (u* − u)`` with ``β`` halved, down to 1/16, whenever a
        step fails to halve the change); ``False`` solves once at the warm start's
        linearization.
    max_relinearizations : int
        Most NLP solves per plan.
    smoothing : float
        ``ε`` of ``|x| ≈ √(x² + ε²)`` in the heading term (radians). It costs at most
        ``α ε`` per stage; much below the default 1e-3 the kink at ``φ̂ = φ_wall``
        leaves IPOPT zig-zagging (at 1e-4, 50–320 iterations and an occasional
        ``max_iter`` with the start 6.5–8 cm from the wall, against 38–78 at 1e-3).
    ipopt_options : dict, optional
        Extra ``nlpsol`` options (``"ipopt.*"`` keys; a key without a prefix is
        taken as an IPOPT option, except CasADi's ``print_time`` and ``expand``).
        Checked here: IPOPT must know every name and accept every value
        (``solvers.planning._ipopt_options``).
    input_tol : float
        The re-linearization stops when ``max_i ‖u_i⁺ − u_i‖_∞ < input_tol``.
    violation_weight : float
        ``ρ``: reward lost per unit of slack in the safety (metres) and heading-cap
        (radians) constraints. The constraints are soft so that a start from which
        every sequence violates still gives a plan; ``ρ`` far above the reward's
        sensitivity to the distance (``2d``) makes them exact whenever feasible.
    margin : float
        Added to the safety distance in the constraint, so that the solver's
        tolerance and the frozen linearization do not land the plan just below
        ``s``, where the true reward drops to the penalty.
    distance : str or callable
        Distance method of the true evaluation and of the discrete warm start
        (see :class:`~solvers.planning.DiscreteMaxMinPlanner`); ``"auto"`` by default.
    root_smoothing : float
        ``ε`` of the polygon constraint's ``√(aᵀPa + ε²)`` (the wall's units): the
        constraint is at most ``ε`` more conservative than the exact distance.

    Raises
    ------
    ValueError
        If ``max_iterations`` or ``max_relinearizations`` is not an integer ``> 0``,
        ``tol``, ``smoothing``, ``root_smoothing``, ``input_tol`` or
        ``violation_weight`` is not a finite
        number ``> 0``, ``margin`` is negative, or ``distance`` names no method.
    TypeError
        If ``relinearize`` is not a bool, or
        ``ipopt_options`` is not a dict, has a key that is not a string, or a
        value of a type its option does not take (an
        :class:`~setnmpc.InvalidTypeError` with ``argument="ipopt_options"``).
    InvalidInputError
        If IPOPT has no option of a name in ``ipopt_options`` or refuses its value
        (``argument="ipopt_options"``; the message names the option).

    Notes
    -----
    The NLP and its constraints are described in ``solvers/planning/_continuous_nlp.py``.
    It is built once per problem structure (model, horizon, rewards, walls) and
    cached on the planner. ``Plan.status`` is ``"locally_optimal"`` when the last
    IPOPT solve succeeded and the re-linearization settled (a KKT point of the
    NLP at its final linearization — not a global optimum), otherwise
    ``"not_converged: <reason>"``; the returned inputs are then the best of the
    candidates by true value, never IPOPT's last iterate labelled optimal.
    """

    def __init__(self, max_iterations: int = 200, tol: float = 1e-10, relinearize: bool = True,
                 max_relinearizations: int = 5, smoothing: float = 1e-3,
                 ipopt_options: dict | None = None, input_tol: float = 1e-6,
                 violation_weight: float = 10.0, margin: float = 1e-6,
                 distance: str | DistanceFunction = "auto",
                 root_smoothing: float = 1e-4) -> None:
        _positive(max_iterations, "max_iterations", integer=True)
        _positive(max_relinearizations, "max_relinearizations", integer=True)
        for name, val in (("tol", tol), ("smoothing", smoothing), ("input_tol", input_tol),
                          ("violation_weight", violation_weight),
                          ("root_smoothing", root_smoothing)):
            _positive(val, name)
        _positive(margin, "margin", allow_zero=True)
        if ipopt_options is not None and not isinstance(ipopt_options, dict):
            raise InvalidTypeError("ipopt_options must be a dict, got "
                                   f"{type(ipopt_options).__name__}",
                                   argument='ipopt_options')
        user_options = check_ipopt_options(ipopt_options)
        self.max_iterations, self.tol = int(max_iterations), float(tol)
        self.relinearize = as_bool(relinearize, "relinearize")
        self.max_relinearizations = int(max_relinearizations)
        self.smoothing, self.input_tol = float(smoothing), float(input_tol)
        self.root_smoothing = float(root_smoothing)
        self.violation_weight, self.margin = float(violation_weight), float(margin)
        self.distance = distance
        self._distance = distance_function(distance)
        self._options = {**_IPOPT_QUIET, "ipopt.max_iter": self.max_iterations,
                         "ipopt.tol": self.tol}
        self._options.update(user_options)
        self._cache = NLPCache()

    # -- checks ------------------------------------------------------------------
    @staticmethod
    def _check(problem: object, state_set: object) -> PlanningProblem:
        if not isinstance(problem, PlanningProblem):
            raise InvalidTypeError("problem must be a PlanningProblem, got "
                                   f"{type(problem).__name__}",
                                   argument='problem')
        if problem.input_bounds is None:
            raise InvalidInputError("ContinuousPlanner needs a box of inputs: problem.input_bounds "
                                    "is None", argument="problem")
        if not isinstance(state_set, GaussianSet) or state_set.dim != problem.model.nx:
            raise InvalidTypeError("state_set must be a GaussianSet of dimension "
                                   f"{problem.model.nx}{problem.state_hint}",
                                   argument='state_set')
        rewards = (("stage_reward", problem.stage_reward), ("terminal_reward", problem.terminal))
        if not all(isinstance(reward, WallFollowingReward) for _, reward in rewards):
            try:
                check_symbolic(problem)
            except NotSymbolic as err:
                raise InvalidInputError(
                    "ContinuousPlanner needs the wall-following reward or rewards that state "
                    f"themselves symbolically: {err.reason}", argument="problem") from err
            return problem
        for name, reward in rewards:
            wall_members(cast(WallFollowingReward, reward), f"problem.{name}")
        return problem

    @staticmethod
    def _box_sequence(problem: PlanningProblem, seq: ArrayLike, name: str) -> np.ndarray:
        lo, hi = problem.input_bounds  # type: ignore[misc]
        arr = as_float_array(seq, name)
        n, nu = problem.horizon, problem.model.nu
        if arr.ndim == 1 and nu == 1:
            arr = arr.reshape(-1, 1)
        if arr.shape != (n, nu) or not np.all(np.isfinite(arr)):
            alt = f" or ({n},)" if nu == 1 else ""
            raise InvalidInputError(f"{name} must be a finite input sequence of shape ({n}, {nu})"
                                    f"{alt}, got {np.shape(seq)}", argument=name)
        scale = 1e-9 * np.maximum(1.0, np.abs(hi - lo))
        if np.any(arr < lo - scale) or np.any(arr > hi + scale):
            raise InvalidInputError(f"{name} must lie in problem.input_bounds", argument=name)
        return np.clip(arr, lo, hi)

    # -- one linearization and one NLP solve -----------------------------------------
    def _parameters(self, problem: PlanningProblem, built: BuiltNLP, state_set: GaussianSet,
                    u: np.ndarray, dist: DistanceFunction) -> tuple[np.ndarray, np.ndarray]:
        """NLP parameters at the linearization along ``u`` and the auxiliary start values."""
        sets = problem.predict_sequence(state_set, u)
        c = np.array([s.center for s in sets])
        x = np.array([s.mean_set.shape for s in sets])
        cov = np.array([s.cov for s in sets])
        d_hat = problem.bias_set.center
        nominal = problem.model.step_batch(c[:-1], u, None, d_hat)
        parts = [c[0], d_hat, (c[1:] - nominal).ravel()]
        guess = []
        for i, stage in enumerate(built.stages):
            pos_c, pos_x = stage.reward.measured_ellipsoids(c[i + 1:i + 2], x[i + 1:i + 2],
                                                            cov[i + 1:i + 2])
            if len(stage.members) > 1:
                dists = np.array([dist(pos_c, pos_x, m)[0] for m in stage.members])
            else:
                dists = np.zeros(1)
            parts.append(stage_parameters(stage, pos_c[0], pos_x[0], dists))
            guess.extend(auxiliary_guess(stage, pos_c[0], pos_x[0]))
        return np.concatenate(parts), np.concatenate([np.zeros(0), *guess])

    @staticmethod
    def _bounds(problem: PlanningProblem, built: BuiltNLP) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = problem.input_bounds  # type: ignore[misc]
        n, decisions = problem.horizon, len(problem.block_lengths)
        lbx = np.full(built.n_vars, -np.inf)
        ubx = np.full(built.n_vars, np.inf)
        lbx[:built.n_inputs] = np.tile(lo, decisions)
        ubx[:built.n_inputs] = np.tile(hi, decisions)
        lbx[built.n_inputs:built.n_inputs + 2 * n] = 0.0  # slacks ξ, η
        for stage, vslices in zip(built.stages, built.var_slices, strict=True):
            for member, sl in zip(stage.members, vslices, strict=True):
                if sl.stop > sl.start:
                    # a member with multipliers has vertices (wall_members checked)
                    vertices = cast(np.ndarray, member_vertices(member))
                    lbx[sl.stop - len(vertices):sl.stop] = 0.0  # λ ≥ 0
        return lbx, ubx

    def _solve_nlp(self, built: BuiltNLP, params: np.ndarray, x0: np.ndarray,
                   lbx: np.ndarray, ubx: np.ndarray) -> tuple[np.ndarray, dict]:
        try:
            res = built.solver(x0=x0, p=params, lbx=lbx, ubx=ubx, lbg=built.lbg, ubg=built.ubg)
        except RuntimeError as err:
            return x0, {"success": False, "return_status": f"error: {err}", "iter_count": 0}
        return np.asarray(res["x"]).ravel(), built.solver.stats()

    # -- the plan ----------------------------------------------------------------
    def solve(self, problem: PlanningProblem, state_set: GaussianSet,
              warm_start: ArrayLike | None = None) -> Plan:
        """Best input sequence in the box of ``problem`` from ``state_set``.

        Parameters
        ----------
        problem : PlanningProblem
            Needs ``input_bounds`` and wall-following rewards.
        state_set : GaussianSet
            ``S_0``.
        warm_start : array_like, shape (N,) or (N, nu), optional
            Input values (inside the box) to start from. By default the discrete
            planner's best sequence over ``problem.inputs`` (if given and inside
            the box), else the box centre. With move blocking
            (``problem.blocks``) the NLP has one input per block, and a warm start
            is held from each block's first step.

        Returns
        -------
        Plan
            ``stats`` holds ``nodes_evaluated``, ``nodes_pruned``,
            ``incumbent_evaluations``, ``exact_solves`` and ``approximate_evaluations``
            (of the discrete warm start, the linearizations and the true
            evaluations; distances of an approximate method or a callable count as
            approximate),
            ``seconds``, ``ipopt_iterations`` (total), ``relinearizations`` (NLP
            solves), ``ipopt_status`` (the last solve's ``return_status``),
            ``used_warm_start`` (the warm start scored higher than every NLP
            solution), ``warm_start_value``, ``nlp_value`` (true value of the last
            NLP solution), ``nlp_cached``, and ``safety_violation`` /
            ``heading_violation``: the largest ``s − d(S_i, W)`` and
            ``|φ̂_i − φ_wall| − φ_max`` along the plan (0 when the constraints hold; the
            soft constraints let a start from which every sequence violates still
            get a plan, and ``status`` then still describes the NLP solve).

        Raises
        ------
        TypeError, ValueError
            On a bad problem, state set or warm start.
        """
        t0 = time.perf_counter()
        prob = self._check(problem, state_set)
        state_set = prob.planning_set(state_set)
        dist = CountingDistance(self._distance)
        stats: dict[str, Any] = dict.fromkeys(_SEARCH_COUNTS, 0)
        start = self._start(prob, state_set, warm_start, stats)
        evaluate = partial(prob.evaluate, state_set, distance=dist)
        if not isinstance(prob.stage_reward, WallFollowingReward) or \
                not isinstance(prob.terminal, WallFollowingReward):
            out = maximise(prob, state_set, start, evaluate, self._options, self.relinearize,
                           self.max_relinearizations, self.input_tol)
            best_u, plan_status = out.pop("inputs"), out.pop("status")
            self._count_distances(stats, dist)
            stats.update(out, nlp="symbolic reward", seconds=time.perf_counter() - t0)
            return Plan(inputs=best_u[:, 0] if prob.model.nu == 1 else best_u,
                        value=stats.pop("value"), stats=stats, indices=None,
                        predicted=prob.predict_sequence(state_set, best_u),
                        status=plan_status)
        build = partial(build_nlp, smoothing=self.smoothing,
                        root_smoothing=self.root_smoothing,
                        violation_weight=self.violation_weight, margin=self.margin,
                        options=self._options)
        built, cached = self._cache.get(prob, build)
        lbx, ubx = self._bounds(prob, built)
        lo, hi = prob.input_bounds  # type: ignore[misc]
        starts = list(prob.block_starts)

        best_u, best = start, evaluate(start)
        warm_value, used_warm = best, True
        u, x0 = start, None
        iterations, solves, status, settled = 0, 0, "", False
        value, step, last_change = -np.inf, 1.0, np.inf
        for _ in range(self.max_relinearizations if self.relinearize else 1):
            params, aux = self._parameters(prob, built, state_set, u, dist)
            guess = np.concatenate([u[starts].ravel(), np.zeros(2 * prob.horizon), aux])
            if x0 is not None:
                guess[:built.n_inputs] = x0[:built.n_inputs]
            x_opt, info = self._solve_nlp(built, params, guess, lbx, ubx)
            solves += 1
            iterations += int(info.get("iter_count", 0))
            status = str(info.get("return_status", "unknown"))
            if not info.get("success", False):
                break
            x0 = x_opt
            u_new = prob.held_sequence(np.clip(x_opt[:built.n_inputs].reshape(len(starts), -1),
                                               lo, hi))
            value = evaluate(u_new)
            if value >= best:
                best_u, best, used_warm = u_new, value, False
            change = float(np.max(np.abs(u_new - u)))
            if change < self.input_tol:
                settled = True
                break
            # A fixed-point step that does not contract (e.g. a 2-cycle) is damped.
            if change > 0.5 * last_change:
                step = max(0.5 * step, 1.0 / 16.0)
            last_change = change
            u = u + step * (u_new - u)
        success = bool(info.get("success", False))
        if not success:
            plan_status = f"not_converged: {status}"
        elif self.relinearize and not settled:
            plan_status = "not_converged: relinearization limit"
        else:
            plan_status = "locally_optimal"
        predicted = prob.predict_sequence(state_set, best_u)
        safety, heading = self._violations(prob, predicted, dist)
        self._count_distances(stats, dist)
        stats.update(seconds=time.perf_counter() - t0, nlp="wall-following",
                     ipopt_iterations=iterations, relinearizations=solves,
                     ipopt_status=status, ipopt_success=success,
                     used_warm_start=used_warm, warm_start_value=warm_value,
                     nlp_value=value, nlp_cached=cached, safety_violation=safety,
                     heading_violation=heading)
        plan_inputs = best_u[:, 0] if prob.model.nu == 1 else best_u
        return Plan(inputs=plan_inputs, value=best, stats=stats, indices=None,
                    predicted=predicted, status=plan_status)

    def _count_distances(self, stats: dict, dist: CountingDistance) -> None:
        key = "exact_solves" if is_exact(self.distance) else "approximate_evaluations"
        stats[key] += dist.count

    @staticmethod
    def _violations(problem: PlanningProblem, predicted: list[GaussianSet],
                    dist: DistanceFunction) -> tuple[float, float]:
        """Largest ``s − d(S_i, W)`` and ``|φ̂_i − φ_wall| − φ_max`` over ``i ≥ 1`` (≥ 0)."""
        safety = heading = 0.0
        for i, s in enumerate(predicted[1:]):
            # solve() comes here with wall-following rewards only
            reward = cast(WallFollowingReward, problem.terminal_at() if i == problem.horizon - 1
                          else problem.stage_reward_at(i + 1))
            pos_c, pos_x = reward.measured_ellipsoids(s.center[None], s.mean_set.shape[None],
                                                      s.cov[None])
            d = float(dist(pos_c, pos_x, reward.wall)[0])
            safety = max(safety, float(reward.safety_distance) - d)
            if reward.heading_index is not None and reward.heading_cap is not None:
                dev = abs(s.center[reward.heading_index] - reward.wall_heading)
                heading = max(heading, dev - float(reward.heading_cap))
        return safety, heading

    def _start(self, problem: PlanningProblem, state_set: GaussianSet, warm_start: ArrayLike | None,
               stats: dict) -> np.ndarray:
        """The warm-start sequence ``(N, nu)``: given, discrete plan, or box centre.

        With move blocking a given sequence is held from each block's first step.
        """
        if warm_start is not None:
            seq = self._box_sequence(problem, warm_start, "warm_start")
            return problem.held_sequence(seq[list(problem.block_starts)])
        lo, hi = problem.input_bounds  # type: ignore[misc]
        if problem.inputs is not None and np.all((problem.inputs >= lo) & (problem.inputs <= hi)):
            plan = DiscreteMaxMinPlanner(distance=self.distance).solve(problem, state_set)
            for key in _SEARCH_COUNTS:
                stats[key] += int(plan.stats.get(key, 0))
            return self._box_sequence(problem, plan.inputs, "the discrete plan")
        return np.tile(0.5 * (lo + hi), (problem.horizon, 1))
