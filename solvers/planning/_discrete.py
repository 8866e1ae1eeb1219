"""The discrete max–min planner: batched tree search with branch and bound.

Maximises the cumulative set reward (eq. 17 of Hekler et al. [1]_ with the
worst-member reward) over all input sequences in ``Uᴺ``:

    max_{u ∈ Uᴺ}  Σ_{i=0}^{N−1} [ r(S_i) + q(u_i) ] + r_T(S_N).

The tree is evaluated level by level: all children of a level are predicted in one
call of :meth:`formulations.PlanningProblem.predict_step` (one mapped CasADi evaluation) and
scored in one batched distance evaluation. Branch and bound drops a node when an
upper bound of everything it could still collect,

    acc + (N − d)·sup q + (N − d − 1)·sup r + sup r_T,

does not beat the best complete sequence found so far (the incumbent: the shifted
previous plan or, for large trees, a greedy dive). Cheap distance bounds (bounding
ball below, sampled boundary above) bound each new node's reward before any exact
distance is solved, so exact solves are spent only on nodes that survive them.

By default a level is predicted (and, for rewards that state themselves
symbolically, scored) by one compiled CasADi kernel per node step mapped over the
level (:mod:`solvers.planning._level_kernel`); each parent set is factored once and its
factors serve all its children. A model or reward the kernel cannot express runs
on the batched numpy path instead, with the reason in ``Plan.stats``.

References
----------
.. [1] A. Hekler, D. Lyons, B. Noack and U. D. Hanebeck, "Nonlinear model predictive
   control considering stochastic and systematic uncertainties with sets of
   densities", Proc. IEEE International Conference on Control Applications (CCA),
   2010.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from formulations.planning import PlanningProblem
from formulations.rewards import DistanceFunction
from setnmpc import GaussianSet
from setnmpc.errors import BatchError, InvalidInputError, InvalidTypeError, PlanningError
from setnmpc.validation import as_bool, as_choice

from ..distance import CountingDistance, distance_function, is_exact
from ._level_kernel import KernelUnavailable, LevelKernel, input_set, level_kernel, trusted_set
from ._plan import Plan

#: Kernel modes of :class:`DiscreteMaxMinPlanner`.
KERNEL_MODES = ("auto", "compiled", "interpreted", "batched")
#: On the kernel path, trees with at least this many nodes get a first incumbent (the
#: greedy dive and the shifted previous plan); smaller trees are evaluated whole, which
#: is faster there (``benchmarks/bench_planner.py`` measures both).
INCUMBENT_MIN_TREE = 1000


def check_tree_arguments(problem: object, state_set: object, planner: str) -> None:
    """The arguments of a tree planner's ``solve``: a problem with a discrete input set
    and a set of densities of the model's dimension.

    Raises
    ------
    TypeError, ValueError
        Naming the argument.
    """
    if not isinstance(problem, PlanningProblem):
        raise InvalidTypeError(f"problem must be a PlanningProblem, got {type(problem).__name__}",
                               argument='problem')
    if problem.inputs is None:
        raise InvalidInputError(f"{planner} needs a discrete input set (problem.inputs)")
    if not isinstance(state_set, GaussianSet) or state_set.dim != problem.model.nx:
        raise InvalidTypeError(f"state_set must be a GaussianSet of dimension {problem.model.nx}",
                               argument='state_set')


class _Level:
    """Frontier of the tree: index paths and their sets, batched (factors on demand)."""

    def __init__(self, paths: np.ndarray, centers: np.ndarray, shapes: np.ndarray,
                 covs: np.ndarray, acc: np.ndarray) -> None:
        self.paths, self.centers, self.shapes, self.covs, self.acc = (
            paths, centers, shapes, covs, acc)
        self.factors: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def take(self, keep: np.ndarray) -> _Level:
        return _Level(self.paths[keep], self.centers[keep], self.shapes[keep], self.covs[keep],
                      self.acc[keep])


class DiscreteMaxMinPlanner:
    """Exact maximiser of the set reward over a discrete input set, batched per level.

    Parameters
    ----------
    distance : str or callable
        Distance method inside the rewards: ``"auto"`` (default: the fastest exact
        method for the wall; closed forms inside the kernel), ``"socp"`` (the batched
        cvxpy/Clarabel SOCP, one solve per tree level), another exact method of
        :mod:`solvers.distance`, an approximation (``"center"``, ``"ball"``,
        ``"sampled"``) to compare, or a callable ``(centers, shapes, wall) -> distances``.
    prune : bool
        Branch and bound (the result equals exhaustive enumeration either way).
    distance_bounds : bool or "auto"
        Use bounding-ball / sampled-boundary distance bounds to skip exact solves
        (only with an exact ``distance``, whose value they bound). ``"auto"`` uses
        them with the SOCP, where an exact solve costs far more than the bounds.
    warm_start : bool
        Start the incumbent from the previous plan shifted by one step.
    kernel : {"auto", "compiled", "interpreted", "batched"}
        How a level is predicted and scored: ``"auto"`` the compiled kernel
        (interpreted when no C compiler is found or ``SETNMPC_COMPILE=0``),
        ``"compiled"`` always try to compile, ``"interpreted"`` the same CasADi
        kernel uninterpreted by C, ``"batched"`` the numpy path
        (:meth:`formulations.PlanningProblem.predict_step` and
        :meth:`formulations.SetReward.state_values`).
        The kernel scores the sets itself only with ``distance="auto"`` and a reward
        that states itself symbolically; otherwise it predicts and the batched
        rewards score. ``Plan.stats["path"]`` says what ran and
        ``stats["fallback_reason"]`` why not the compiled kernel.

    Raises
    ------
    ValueError
        For an unknown ``kernel`` mode or a ``distance`` that names no method.
    """

    def __init__(self, distance: str | DistanceFunction = "auto", prune: bool = True,
                 distance_bounds: bool | str = "auto", warm_start: bool = True,
                 kernel: str = "auto") -> None:
        as_choice(kernel, "kernel", tuple(KERNEL_MODES))
        prune, warm_start = as_bool(prune, "prune"), as_bool(warm_start, "warm_start")
        if not (distance_bounds == "auto" or isinstance(distance_bounds, (bool, np.bool_))):
            raise InvalidInputError("distance_bounds must be True, False or 'auto', got "
                                    f"{distance_bounds!r}", argument="distance_bounds")
        self.kernel = kernel
        self.distance = distance
        self._distance = distance_function(distance)
        if distance_bounds == "auto":
            distance_bounds = distance == "socp"
        self._bounds = bool(distance_bounds) and prune and is_exact(distance)
        self._lower = distance_function("ball")
        self._upper = distance_function("sampled")
        self.prune = prune
        self.warm_start = warm_start
        self._previous: np.ndarray | None = None
        self._distance_exact = is_exact(distance)
        self._active: LevelKernel | None = None
        self._kernel_rewards = False

    def reset(self) -> None:
        """Forget the previous plan (no warm start for the next solve)."""
        self._previous = None

    # -- helpers -------------------------------------------------------------------
    @staticmethod
    def _remaining_sup(problem: PlanningProblem, depth: int) -> float:
        """Upper bound of what a node at ``depth`` can still collect."""
        n = problem.horizon
        if depth >= n:
            return 0.0
        stage, term = problem.stage_reward, problem.terminal
        total = term.state_sup + (n - depth) * stage.input_sup
        if n - depth - 1 > 0:
            total += (n - depth - 1) * stage.state_sup
        return float(total)

    def _expand(self, problem: PlanningProblem, level: _Level, depth: int,
                dist: DistanceFunction, incumbent: float, stats: dict,
                only: ArrayLike | None = None, counter: str = "nodes_evaluated") -> _Level:
        """Children at ``depth + 1`` of every node (or of inputs ``only``), scored.

        Their number is added to ``stats[counter]``, and each pruned node's
        descendants to ``stats["nodes_skipped"]``.
        """
        inputs = input_set(problem)
        choices = np.arange(len(inputs)) if only is None else np.asarray(only)
        k = len(choices)
        m = len(level.acc)
        paths = np.concatenate([np.repeat(level.paths, k, axis=0),
                                np.tile(choices, m)[:, None]], axis=1)
        u = inputs[paths[:, -1]]
        terminal = depth + 1 == problem.horizon
        values = np.full(len(u), np.nan)
        kernel = self._active
        if kernel is not None:
            if level.factors is None:
                level.factors = kernel.factor(level.shapes, self._inputs)
            out = kernel.children(level.centers, level.shapes, level.covs, level.factors,
                                  depth + 1, self._inputs)
            if only is not None:
                pick = (np.arange(m)[:, None] * len(inputs) + choices[None, :]).ravel()
                out = tuple(o[pick] for o in out)
            c, x, cov = out[:3]
            if not np.isfinite(c.sum() + x.sum() + cov.sum()):
                bad = ~(np.all(np.isfinite(c), axis=1) & np.all(np.isfinite(x), axis=(1, 2))
                        & np.all(np.isfinite(cov), axis=(1, 2)))
                i = int(np.flatnonzero(bad)[0])
                raise PlanningError("prediction failed: the predicted set is not finite",
                                    tuple(inputs[paths[i]].ravel().tolist()))
            if self._kernel_rewards:
                values = out[4] if terminal else out[3]
                stats["exact_solves"] += len(u)
                return self._scored(problem, paths, (c, x, cov), values, level.acc, k, depth,
                                    incumbent, stats, counter)
        else:
            try:
                c, x, cov = problem.predict_step_trusted(
                    np.repeat(level.centers, k, axis=0), np.repeat(level.shapes, k, axis=0),
                    np.repeat(level.covs, k, axis=0), u, depth + 1)
            except ValueError as err:
                bad = err.batch_index if isinstance(err, BatchError) else None
                prefix = tuple(inputs[paths[bad]].ravel().tolist()) if bad is not None else ()
                raise PlanningError(f"prediction failed: {err}", prefix) from err
        stats[counter] += len(u)
        acc = np.repeat(level.acc, k) + problem.stage_reward.input_values(u)
        reward = problem.terminal if terminal else problem.stage_reward
        remaining = self._remaining_sup(problem, depth + 1)
        keep = np.ones(len(u), dtype=bool)
        if self._bounds and np.isfinite(incumbent) and np.all(np.isnan(values)):
            stats["approximate_evaluations"] += 2 * len(u)
            bounds = reward.state_bounds(c, x, cov, self._lower, self._upper)
            if bounds is not None:
                lo, hi = bounds
                keep = acc + hi + remaining > incumbent
                known = keep & (lo == hi)
                values[known] = lo[known]
                stats["bound_decided"] += int(np.count_nonzero(known))
        need = keep & np.isnan(values)
        if np.any(need):
            values[need] = reward.state_values(c[need], x[need], cov[need], dist)
        bad = keep & ~np.isfinite(values)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise PlanningError("the reward returned a non-finite value",
                                tuple(inputs[paths[i]].ravel().tolist()))
        acc = acc + np.where(keep, values, 0.0)
        if self.prune and np.isfinite(incumbent):
            keep &= acc + remaining > incumbent
        _count_pruned(stats, int(np.count_nonzero(~keep)), problem.horizon - depth - 1,
                      len(inputs))
        return _Level(paths, c, x, cov, acc).take(keep)

    def _scored(self, problem: PlanningProblem, paths: np.ndarray,
                sets: tuple[np.ndarray, np.ndarray, np.ndarray],
                values: np.ndarray, parent_acc: np.ndarray, k: int, depth: int,
                incumbent: float, stats: dict, counter: str) -> _Level:
        """The kernel's scored children as a level, pruned against ``incumbent``."""
        inputs = input_set(problem)
        u = inputs[paths[:, -1]]
        stats[counter] += len(u)
        acc = np.repeat(parent_acc, k) + problem.stage_reward.input_values(u) + values
        if not np.isfinite(acc.sum()):
            i = int(np.flatnonzero(~np.isfinite(acc))[0])
            raise PlanningError("the reward returned a non-finite value",
                                tuple(inputs[paths[i]].ravel().tolist()))
        level = _Level(paths, *sets, acc)
        if self.prune and np.isfinite(incumbent):
            keep = acc + self._remaining_sup(problem, depth + 1) > incumbent
            pruned = len(keep) - int(np.count_nonzero(keep))
            if pruned:
                _count_pruned(stats, pruned, problem.horizon - depth - 1, len(inputs))
                return level.take(keep)
        return level

    def _root(self, problem: PlanningProblem, state_set: GaussianSet,
              dist: DistanceFunction) -> _Level:
        c = state_set.center[None]
        x = state_set.mean_set.shape[None]
        cov = state_set.cov[None]
        if self._active is not None and self._kernel_rewards:
            r0 = self._active.reward(c, x, cov)
        else:
            r0 = problem.stage_reward.state_values(c, x, cov, dist)
        if not np.all(np.isfinite(r0)):
            raise PlanningError("the reward of the current set is not finite", ())
        return _Level(np.zeros((1, 0), dtype=int), c, x, cov, r0)

    def _follow(self, problem: PlanningProblem, root: _Level, seq: np.ndarray,
                dist: DistanceFunction, stats: dict) -> tuple[float, list[_Level]]:
        """Value of one complete index sequence and the levels along it."""
        levels = [root]
        for depth, idx in enumerate(seq):
            levels.append(self._expand(problem, levels[-1], depth, dist, -np.inf, stats,
                                       only=[idx], counter="incumbent_evaluations"))
        return float(levels[-1].acc[0]), levels

    def _greedy(self, problem: PlanningProblem, root: _Level, dist: DistanceFunction,
                stats: dict) -> tuple[np.ndarray, float, list[_Level]]:
        """Best child at each depth: a cheap first incumbent (and the levels along it)."""
        levels = [root]
        for depth in range(problem.horizon):
            level = self._expand(problem, levels[-1], depth, dist, -np.inf, stats,
                                 counter="incumbent_evaluations")
            levels.append(level.take(np.array([int(np.argmax(level.acc))])))
        return levels[-1].paths[0], float(levels[-1].acc[0]), levels

    # -- the search -----------------------------------------------------------------
    def solve(self, problem: PlanningProblem, state_set: GaussianSet,
              warm_start: object | None = None) -> Plan:
        """Best input sequence of ``problem`` from ``state_set``.

        Parameters
        ----------
        problem : PlanningProblem
            Needs a discrete input set.
        state_set : GaussianSet
            The current set ``S_0``.
        warm_start : sequence of int, optional
            Indices into ``problem.inputs`` of a sequence to start the incumbent
            from; by default the previous plan shifted by one step.

        Returns
        -------
        Plan
        """
        t0 = time.perf_counter()
        check_tree_arguments(problem, state_set, "DiscreteMaxMinPlanner")
        state_set = problem.planning_set(state_set)
        n, k = problem.horizon, len(input_set(problem))
        tree = int(sum(k**d for d in range(1, n + 1)))
        stats: dict[str, Any] = {"nodes_evaluated": 0, "nodes_pruned": 0, "nodes_skipped": 0,
                 "incumbent_evaluations": 0, "bound_decided": 0, "exact_solves": 0,
                 "approximate_evaluations": 0, "tree_size": tree}
        stats.update(self._select_path(problem))
        dist = CountingDistance(self._distance)
        root = self._root(problem, state_set, dist)

        best_seq, best, incumbent_levels = None, -np.inf, None
        if self.prune:
            # On the kernel path a small tree is evaluated whole faster than an
            # incumbent is found; from INCUMBENT_MIN_TREE nodes on the greedy dive
            # and the shifted previous plan each pay for themselves in pruning.
            large = self._active is None or tree >= INCUMBENT_MIN_TREE
            start = self._warm_sequence(warm_start, n, k)
            if start is not None and (large or warm_start is not None):
                best, incumbent_levels = self._follow(problem, root, start, dist, stats)
                best_seq = start
            if large and (start is None or self._active is not None):
                seq, value, path = self._greedy(problem, root, dist, stats)
                if value > best:
                    best_seq, best, incumbent_levels = seq, value, path
        levels = [root]
        for depth in range(n):
            levels.append(self._expand(problem, levels[-1], depth, dist, best, stats))
            if len(levels[-1].acc) == 0:
                break
        leaves = levels[-1]
        if len(leaves.acc) and leaves.paths.shape[1] == n:
            i = int(np.argmax(leaves.acc))
            if leaves.acc[i] > best:
                best_seq, best = leaves.paths[i], float(leaves.acc[i])
        stats["exact_solves"] += dist.count
        if not self._distance_exact:
            stats["approximate_evaluations"] += stats["exact_solves"]
            stats["exact_solves"] = 0
        indices = np.asarray(best_seq, dtype=int)
        self._previous = indices
        u = input_set(problem)[indices]
        predicted = (_path_sets(levels, indices)
                     or (incumbent_levels and _path_sets(incumbent_levels, indices))
                     or problem.predict_sequence(state_set, u))
        stats["seconds"] = time.perf_counter() - t0
        return Plan(inputs=u[:, 0] if problem.model.nu == 1 else u, value=best, stats=stats,
                    indices=indices, predicted=predicted,
                    status="optimal" if self._distance_exact else "approximate-distance")

    def _select_path(self, problem: PlanningProblem) -> dict:
        """Pick the kernel for ``problem`` (or none) and say which path runs and why."""
        self._active, self._kernel_rewards = None, False
        if self.kernel == "batched":
            return {"path": "batched", "fallback_reason": "kernel='batched' requested"}
        try:
            modes: dict[str, bool | str] = {"auto": True, "compiled": "force",
                                            "interpreted": False}
            kernel = level_kernel(problem, compile=modes[self.kernel])
        except KernelUnavailable as err:
            return {"path": "batched", "fallback_reason": err.reason}
        self._active = kernel
        self._inputs = kernel.bind(problem)
        reasons = [] if kernel.compile_reason is None else [kernel.compile_reason]
        if self.distance != "auto":
            reasons.append(f"distance={self.distance!r}: the batched rewards score the "
                           "kernel's sets")
        elif not kernel.has_rewards:
            reasons.append(f"reward not symbolic ({kernel.reward_reason}): the batched "
                           "rewards score the kernel's sets")
        else:
            self._kernel_rewards = True
        return {"path": kernel.path if self._kernel_rewards else f"{kernel.path}+batched",
                "fallback_reason": "; ".join(reasons) or None}

    def _warm_sequence(self, warm_start: object | None, n: int, k: int) -> np.ndarray | None:
        if warm_start is not None:
            seq = np.asarray(warm_start)
            if seq.shape != (n,) or not np.issubdtype(seq.dtype, np.integer) or \
                    np.any(seq < 0) or np.any(seq >= k):
                raise InvalidInputError(f"warm_start must be {n} indices into the input set",
                                        argument='warm_start')
            return seq
        if self.warm_start and self._previous is not None and len(self._previous) == n and \
                np.all(self._previous < k):
            return np.concatenate([self._previous[1:], self._previous[-1:]])
        return None


def _count_pruned(stats: dict, pruned: int, below: int, k: int) -> None:
    """Count ``pruned`` nodes, each with the ``Σ_{j=1}^{below} k^j`` descendants it cuts."""
    stats["nodes_pruned"] += pruned
    stats["nodes_skipped"] += pruned * sum(k**j for j in range(1, below + 1))


def _path_sets(levels: list[_Level], indices: np.ndarray) -> list[GaussianSet] | None:
    """The sets along ``indices`` if the search kept that whole path, else ``None``."""
    if len(levels) != len(indices) + 1:
        return None
    sets = []
    for depth, level in enumerate(levels):
        rows = np.flatnonzero(np.all(level.paths == indices[:depth], axis=1))
        if rows.size == 0:
            return None
        i = int(rows[0])
        sets.append(trusted_set(level.centers[i], level.shapes[i], level.covs[i]))
    return sets
