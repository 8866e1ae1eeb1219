"""The discrete max–min planner: batched tree search with branch and bound.

Maximises the cumulative set reward (eq. 17 of Hekler et al. [1]_ with the
worst-member reward) over all input sequences in ``Uᴺ``:

    max_{u ∈ Uᴺ}  Σ_{i=0}^{N−1} [ r(S_i) + q(u_i) ] + r_T(S_N).

The tree is evaluated level by level: all children of a level are predicted in one
call of :meth:`formulations.PlanningProblem.predict_step` (one mapped CasADi evaluation) and
scored in one batched distance evaluation. Branch and bound drops a node when an
upper bound of everything it could still collect,

    acc + (N − d)·sup q + (N − d − 1)·sup r + sup r_T,

can no longer become the plan — beat the best complete sequence found so far
``V*`` (the incumbent: the shifted previous plan or, for large trees, the best leaf
of a best-first beam dive) when the subtree lies after it in the input set's order,
reach its tie band ``V* − TIE_RTOL·|V*|`` when it holds it or lies before it — so a
subtree is cut before its children are predicted. Of the sequences whose value
ties with the best (within :data:`solvers.planning._ties.TIE_RTOL`, 1e-9
relative), the plan is the first in
the input set's order (lexicographic in the indices into ``U``), so a decision does
not hang on the last bit of a reward (another BLAS kernel, another compiler).
``sup r``, ``sup q`` and ``sup r_T`` are the bounds the rewards declare
(:attr:`SetReward.state_sup`; the wall-following reward's is ``−s²``, a user
reward's default ``+∞`` means none), checked on every evaluated set: a value above
its bound raises
:class:`formulations.rewards.RewardBoundError` naming the reward. A reward that
declares how fast what it reads can change per step (the wall-following reward's
``approach``, :mod:`formulations.reach`) replaces ``sup r`` at each remaining step
by a bound from the node's own last set (how near the safety distance its sets can
still come), which is what cuts on states far from the optimum's reward
(:mod:`solvers.planning._reach`); every evaluated step is checked against the
declared rates. Cheap distance
bounds (bounding ball below, sampled boundary above) bound each new node's reward
before any exact distance is solved, so exact solves are spent only on nodes that
survive them.

The beam dive's first levels hold every node (five, twenty-five, a hundred and
twenty-five with ``|U| = 5`` and 25 kept); when the kernel scores the sets (each row
on its own), the level search takes those levels from the dive and applies its cut
instead of predicting them again (``Plan.stats["nodes_reused"]``).

With move blocking (``PlanningProblem.blocks``) level ``j`` of the tree is
decision ``j``, its input held ``b_j`` steps: each child is predicted ``b_j`` steps
(the later ones by the kernel's held-input function, one child per row), collects
``q(u) + r(S_t)`` at each and may be cut after any of them.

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
from setnmpc.errors import BatchError, InvalidInputError, PlanningError
from setnmpc.validation import as_bool, as_choice, as_float_array, as_int

from ..distance import CountingDistance, distance_function, is_exact
from ._level_kernel import KernelUnavailable, LevelKernel, input_set, level_kernel
from ._plan import Plan, check_tree_arguments
from ._reach import ApproachBounds
from ._ties import tie_band
from ._tree_level import Level, Sets, count_pruned, path_sets, prefix

#: Kernel modes of :class:`DiscreteMaxMinPlanner`.
KERNEL_MODES = ("auto", "compiled", "interpreted", "batched")
#: On the kernel path, trees with at least this many nodes get a first incumbent (the
#: greedy dive and the shifted previous plan); smaller trees are evaluated whole, which
#: is faster there (``benchmarks/bench_planner.py`` measures both).
INCUMBENT_MIN_TREE = 1000
#: Nodes the first-incumbent dive keeps per level (1: the greedy dive). 25 brings the
#: nodes evaluated near those with the optimum as incumbent on the hard states of
#: ``benchmarks/bench_hard_states.py`` (e.g. a wide set at N = 6: 2,760 + 530 dive
#: nodes against 12,450 + 30 with the greedy dive and 1,630 with the optimum).
BEAM_WIDTH = 25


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
    beam_width : int
        On trees of at least ``INCUMBENT_MIN_TREE`` nodes planned without a
        warm start, a first incumbent comes from a best-first beam dive that
        keeps this many nodes per level (1: the greedy dive, which also runs
        beside a warm start); the better the incumbent, the earlier the level
        search cuts a subtree (``benchmarks/bench_hard_states.py`` measures the
        nodes evaluated, and those with the optimum itself as incumbent).

    Raises
    ------
    ValueError
        For an unknown ``kernel`` mode, a ``distance`` that names no method or a
        ``beam_width`` below 1 (a non-integer one is a ``TypeError``).
    """

    def __init__(self, distance: str | DistanceFunction = "auto", prune: bool = True,
                 distance_bounds: bool | str = "auto", warm_start: bool = True,
                 kernel: str = "auto", beam_width: int = BEAM_WIDTH) -> None:
        as_choice(kernel, "kernel", tuple(KERNEL_MODES))
        self.beam_width = as_int(beam_width, "beam_width", minimum=1)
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
        self._incumbent_seq: np.ndarray | None = None
        self._approach: ApproachBounds | None = None
        self._sups: dict[int, float] = {}

    def reset(self) -> None:
        """Forget the previous plan (no warm start for the next solve)."""
        self._previous = None

    # -- helpers -------------------------------------------------------------------
    @staticmethod
    def _remaining_sup(problem: PlanningProblem, step: int) -> float:
        """Upper bound of what a node whose last set is ``S_step`` can still collect.

        ``(N − t)·sup q + (N − t − 1)·sup r + sup r_T`` for ``t = step < N``, the
        rewards' declared bounds (checked on every evaluated set).
        """
        n = problem.horizon
        if step >= n:
            return 0.0
        stage, term = problem.stage_reward, problem.terminal
        total = term.state_sup + (n - step) * stage.input_sup
        if n - step - 1 > 0:
            total += (n - step - 1) * stage.state_sup
        return float(total)

    def _remaining_at(self, problem: PlanningProblem, step: int) -> float:
        """:meth:`_remaining_sup`, once per step and solve."""
        if step not in self._sups:
            self._sups[step] = self._remaining_sup(problem, step)
        return self._sups[step]

    def _expand(self, problem: PlanningProblem, level: Level, depth: int,
                dist: DistanceFunction, incumbent: float, stats: dict,
                only: ArrayLike | None = None, counter: str = "nodes_evaluated") -> Level:
        """Children at level ``depth + 1`` of every node (or of inputs ``only``), scored.

        A child holds its input for the level's block ``b`` (1 without blocking):
        it is predicted ``b`` steps, collecting ``q(u) + r(S_t)`` at each, and may
        be pruned after any of them. Their number is added to ``stats[counter]``,
        and each pruned node's descendants to ``stats["nodes_skipped"]``.
        """
        inputs = input_set(problem)
        choices = np.arange(len(inputs)) if only is None else np.asarray(only)
        k, m = len(choices), len(level.acc)
        paths = np.concatenate([np.repeat(level.paths, k, axis=0),
                                np.tile(choices, m)[:, None]], axis=1)
        # the declared rates bound (and are checked) only where the search can cut
        bounds = self._approach if np.isfinite(incumbent) else None
        reach = None if bounds is None or level.reach is None else \
            ApproachBounds.repeat(level.reach, k)
        u = inputs[paths[:, -1]]
        stats[counter] += len(u)
        first, length = problem.block_starts[depth], problem.block_lengths[depth]
        below = len(problem.block_lengths) - depth - 1
        q = problem.stage_reward.input_values(u)
        acc = np.repeat(level.acc, k)
        sets, values = self._first_step(problem, level, paths, choices, only, first + 1, stats)
        trail: list[Sets] = []
        for j in range(length):
            if j:
                trail.append(sets)
                sets, values = self._held_step(problem, paths, sets, u, first + j + 1, stats)
            remaining = None
            if bounds is not None and reach is not None:
                # the rows of the new sets, checked against their parents' (or the
                # held step's previous set's) before they bound anything
                after = bounds.states(*sets)
                bounds.check(reach, after)
                reach = after
                remaining = bounds.remaining(problem, first + j + 1, reach, len(paths))
            acc, keep = self._score(problem, paths, sets, values, acc + q, first + j + 1,
                                    incumbent, dist, stats, remaining)
            if not np.all(keep):
                count_pruned(stats, int(np.count_nonzero(~keep)), below, len(inputs))
                paths, u, q, acc = paths[keep], u[keep], q[keep], acc[keep]
                sets = (sets[0][keep], sets[1][keep], sets[2][keep])
                trail = [(c[keep], x[keep], v[keep]) for c, x, v in trail]
                if reach is not None:
                    reach = ApproachBounds.take(reach, keep)
        return Level(paths, *sets, acc, trail, reach)

    def _first_step(self, problem: PlanningProblem, level: Level, paths: np.ndarray,
                    choices: np.ndarray, only: ArrayLike | None, step: int, stats: dict
                    ) -> tuple[Sets, np.ndarray]:
        """The children's sets ``S_step`` and, when the kernel scores them, their rewards."""
        inputs = input_set(problem)
        k = len(choices)
        kernel = self._active
        if kernel is None:
            sets = self._batched_step(problem, paths, np.repeat(level.centers, k, axis=0),
                                      np.repeat(level.shapes, k, axis=0),
                                      np.repeat(level.covs, k, axis=0),
                                      inputs[paths[:, -1]], step)
            return sets, np.full(len(paths), np.nan)
        if level.factors is None:
            level.factors = kernel.factor(level.shapes, self._inputs)
        out = kernel.children(level.centers, level.shapes, level.covs, level.factors, step,
                              self._inputs)
        if only is not None:
            pick = (np.arange(len(level.acc))[:, None] * len(inputs) + choices[None, :]).ravel()
            out = tuple(o[pick] for o in out)
        return self._kernel_result(problem, paths, out, step, stats)

    def _held_step(self, problem: PlanningProblem, paths: np.ndarray, sets: Sets,
                   u: np.ndarray, step: int, stats: dict) -> tuple[Sets, np.ndarray]:
        """``S_step`` of every row from its ``S_{step−1}`` under its own (held) input."""
        kernel = self._active
        if kernel is None:
            return (self._batched_step(problem, paths, *sets, u, step),
                    np.full(len(paths), np.nan))
        factors = kernel.factor(sets[1], self._inputs)
        out = kernel.held(*sets, factors, step, self._inputs, u)
        return self._kernel_result(problem, paths, out, step, stats)

    def _kernel_result(self, problem: PlanningProblem, paths: np.ndarray,
                       out: tuple[np.ndarray, ...], step: int, stats: dict
                       ) -> tuple[Sets, np.ndarray]:
        c, x, cov = out[:3]
        if not np.isfinite(c.sum() + x.sum() + cov.sum()):
            bad = ~(np.all(np.isfinite(c), axis=1) & np.all(np.isfinite(x), axis=(1, 2))
                    & np.all(np.isfinite(cov), axis=(1, 2)))
            raise PlanningError("prediction failed: the predicted set is not finite",
                                prefix(problem, paths, int(np.flatnonzero(bad)[0])))
        if not self._kernel_rewards:
            return (c, x, cov), np.full(len(c), np.nan)
        stats["exact_solves"] += len(c)
        return (c, x, cov), (out[4] if step == problem.horizon else out[3])

    @staticmethod
    def _batched_step(problem: PlanningProblem, paths: np.ndarray, centers: np.ndarray,
                      shapes: np.ndarray, covs: np.ndarray, u: np.ndarray, step: int) -> Sets:
        try:
            return problem.predict_step_trusted(centers, shapes, covs, u, step)
        except ValueError as err:
            bad = err.batch_index if isinstance(err, BatchError) else None
            where = prefix(problem, paths, bad) if bad is not None else ()
            raise PlanningError(f"prediction failed: {err}", where) from err

    def _score(self, problem: PlanningProblem, paths: np.ndarray, sets: Sets,
               values: np.ndarray, acc: np.ndarray, step: int, incumbent: float,
               dist: DistanceFunction, stats: dict,
               remaining: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``acc + r(S_step)`` (``r_T`` at ``N``) and which rows survive the bounds.

        ``values`` are the kernel's rewards, or NaN where they are still to be
        computed: the distance bounds may decide or cut a row first. ``remaining``
        is each row's bound of what it can still collect from the rewards' declared
        rates (:mod:`solvers.planning._reach`); ``None``: the constant
        :meth:`_remaining_sup`.
        """
        terminal = step == problem.horizon
        # the rewards at the plant's time of S_step (moving walls; itself otherwise)
        reward = problem.terminal_at() if terminal else problem.stage_reward_at(step)
        remaining_bound: np.ndarray | float = self._remaining_at(problem, step) \
            if remaining is None else remaining
        keep = np.ones(len(acc), dtype=bool)
        c, x, cov = sets
        if self._bounds and np.isfinite(incumbent) and np.all(np.isnan(values)):
            stats["approximate_evaluations"] += 2 * len(acc)
            bounds = reward.state_bounds(c, x, cov, self._lower, self._upper)
            if bounds is not None:
                lo, hi = bounds
                keep = self._survives(paths, acc + hi + remaining_bound, incumbent)
                known = keep & (lo == hi)
                values[known] = lo[known]
                stats["bound_decided"] += int(np.count_nonzero(known))
        need = keep & np.isnan(values)
        if np.any(need):
            values[need] = reward.state_values(c[need], x[need], cov[need], dist)
        bad = keep & ~np.isfinite(values)
        if np.any(bad):
            raise PlanningError("the reward returned a non-finite value",
                                prefix(problem, paths, int(np.flatnonzero(bad)[0])),
                                argument="terminal_reward" if terminal and
                                problem.terminal_reward is not None else "stage_reward")
        reward.check_state_values(values[keep], "terminal_reward" if terminal and
                                  problem.terminal_reward is not None else "stage_reward")
        acc = acc + np.where(keep, values, 0.0)
        if self.prune and np.isfinite(incumbent):
            keep &= self._survives(paths, acc + remaining_bound, incumbent)
        return acc, keep

    def _survives(self, paths: np.ndarray, bound: np.ndarray, incumbent: float) -> np.ndarray:
        """``bound >= _cut(paths, incumbent)``, the input order looked at only where it
        decides: every row's cut is the tie band's edge or just above ``V*``."""
        low = incumbent - tie_band(incumbent)
        keep = bound >= low
        band = keep & (bound < np.nextafter(incumbent, np.inf))
        if np.any(band):
            rows = np.flatnonzero(band)
            keep[rows] = bound[rows] >= self._cut(paths[rows], incumbent)
        return keep

    def _cut(self, paths: np.ndarray, incumbent: float) -> np.ndarray:
        """The least upper bound with which a row may still become the plan.

        A subtree that lies wholly after the incumbent sequence in the input set's
        order must beat it (``> V*``: a tie goes to the incumbent); one that holds it
        or lies before it must reach its tie band ``V* − TIE_RTOL·|V*|`` (a tie goes
        to the earlier sequence). Without an incumbent sequence, the band for all.
        """
        seq = self._incumbent_seq
        low = incumbent - tie_band(incumbent)
        if seq is None or paths.shape[1] == 0:
            return np.full(len(paths), low)
        depth = paths.shape[1]
        head = seq[:depth]
        differs = paths != head
        first = np.argmax(differs, axis=1)
        rows = np.arange(len(paths))
        after = differs[rows, first] & (paths[rows, first] > head[first])
        # a node on the incumbent's own path holds earlier sequences only if the
        # incumbent's remaining indices are not all 0 (the first completion)
        on_path = ~differs.any(axis=1)
        if not np.any(seq[depth:] > 0):
            after |= on_path
        return np.where(after, np.nextafter(incumbent, np.inf), low)

    def _root(self, problem: PlanningProblem, state_set: GaussianSet,
              dist: DistanceFunction) -> Level:
        c = state_set.center[None]
        x = state_set.mean_set.shape[None]
        cov = state_set.cov[None]
        if self._active is not None and self._kernel_rewards:
            r0 = self._active.reward(c, x, cov, problem.time)
        else:
            r0 = problem.stage_reward_at(0).state_values(c, x, cov, dist)
        if not np.all(np.isfinite(r0)):
            raise PlanningError("the reward of the current set is not finite", (),
                                argument="stage_reward")
        declared = ApproachBounds.of(problem, c, x, cov) if self.prune else None
        self._approach, reach = (None, None) if declared is None else declared
        return Level(np.zeros((1, 0), dtype=int), c, x, cov, r0, reach=reach)

    def _follow(self, problem: PlanningProblem, root: Level, seq: np.ndarray,
                dist: DistanceFunction, stats: dict) -> tuple[float, list[Level]]:
        """Value of one complete index sequence and the levels along it."""
        levels = [root]
        for depth, idx in enumerate(seq):
            levels.append(self._expand(problem, levels[-1], depth, dist, -np.inf, stats,
                                       only=[idx], counter="incumbent_evaluations"))
        return float(levels[-1].acc[0]), levels

    def _greedy(self, problem: PlanningProblem, root: Level, dist: DistanceFunction,
                stats: dict, beam_width: int
                ) -> tuple[np.ndarray, float, list[Level], list[Level]]:
        """A beam dive: the ``beam_width`` best nodes kept at each level, their best
        leaf a first incumbent (and the levels along it).

        Width 1 is the greedy dive; the nodes are ranked by the reward they
        collected (without declared rates every node of a level has the same
        remaining bound, so these are the best by bound). A level that keeps
        every node keeps them in the tree's order. Also returns the *complete*
        levels: every child of a level that kept every node, one step each (no
        move blocking), which the level search takes instead of predicting them
        again (:meth:`_reuse`).
        """
        levels, complete = [root], []
        whole = True  # every node of levels[-1] was kept
        for depth in range(len(problem.block_lengths)):
            level = self._expand(problem, levels[-1], depth, dist, -np.inf, stats,
                                 counter="incumbent_evaluations")
            whole = whole and problem.block_lengths[depth] == 1
            if whole:
                complete.append(level)
            if beam_width >= len(level.acc):
                levels.append(level)
                continue
            whole = False
            levels.append(level.take(np.argsort(-self._promise(problem, level, depth),
                                                kind="stable")[:beam_width]))
        best = int(np.argmax(levels[-1].acc))
        return levels[-1].paths[best], float(levels[-1].acc[best]), levels, complete

    def _reuse(self, problem: PlanningProblem, parents: Level, complete: Level, depth: int,
               incumbent: float, stats: dict) -> Level:
        """The children of ``parents`` taken from a complete dive level, cut as :meth:`_expand`
        cuts them.

        ``complete`` holds every child of every node at ``depth`` in the tree's order
        (parent by parent, children in the input set's order), each predicted and
        scored exactly as :meth:`_expand` would (one step, the same kernel rows), so
        taking the rows of the surviving ``parents`` and applying the same cut gives
        the level :meth:`_expand` would return, bit for bit. Counted as evaluated
        (the search covers them) and in ``stats["nodes_reused"]``.
        """
        k = len(input_set(problem))
        # a node's row among all nodes of its depth: its path read as a base-k number
        rank = parents.paths @ (k ** np.arange(depth - 1, -1, -1)) if depth else \
            np.zeros(1, dtype=int)
        rows = (rank[:, None] * k + np.arange(k)[None, :]).ravel()
        level = complete.take(rows)
        stats["nodes_evaluated"] += len(rows)
        stats["nodes_reused"] += len(rows)
        step = problem.block_starts[depth] + 1
        remaining: np.ndarray | float = self._remaining_at(problem, step)
        bounds = self._approach if np.isfinite(incumbent) else None
        if bounds is not None and parents.reach is not None:
            level.reach = bounds.states(level.centers, level.shapes, level.covs)
            bounds.check(ApproachBounds.repeat(parents.reach, k), level.reach)
            remaining = bounds.remaining(problem, step, level.reach, len(rows))
        if not (self.prune and np.isfinite(incumbent)):
            return level
        keep = self._survives(level.paths, level.acc + remaining, incumbent)
        if not np.all(keep):
            below = len(problem.block_lengths) - depth - 1
            count_pruned(stats, int(np.count_nonzero(~keep)), below, k)
            level = level.take(keep)
        return level

    def _promise(self, problem: PlanningProblem, level: Level, depth: int) -> np.ndarray:
        """What each node of ``level`` collected, plus its bound of what it can still
        collect when a reward declares rates (the same for all nodes otherwise)."""
        if self._approach is None or len(level.acc) == 0:
            return level.acc
        step = problem.block_starts[depth] + problem.block_lengths[depth]
        state = self._approach.states(level.centers, level.shapes, level.covs)
        return level.acc + self._approach.remaining(problem, step, state, len(level.acc))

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
            ``N`` indices into ``problem.inputs`` (one per step, as
            ``Plan.indices``) of a sequence to start the incumbent from; with
            move blocking, the index at each block's first step is the block's.
            By default the previous plan shifted by one step.

        Returns
        -------
        Plan
            With move blocking (``problem.blocks``) the tree has one level per block;
            ``inputs`` and ``indices`` are the held sequence of ``N`` steps,
            ``predicted`` its ``N + 1`` sets, and ``value`` equals
            ``problem.evaluate(state_set, inputs)``.

        Raises
        ------
        RewardBoundError
            If a reward scores an evaluated set above its declared ``state_sup``
            (or an input above ``input_sup``): the pruning bound would be wrong.
        PlanningError
            If a prediction or a reward is not finite, naming the input prefix.
        InvalidInputError
            If the stage reward's input part ``q(u)`` is not finite for an input of the
            set, or ``warm_start`` is not ``N`` indices into it
            (``argument="stage_reward"`` / ``"warm_start"``).
        """
        t0 = time.perf_counter()
        check_tree_arguments(problem, state_set, "DiscreteMaxMinPlanner")
        state_set = problem.planning_set(state_set)
        inputs = input_set(problem)
        input_values = np.asarray(problem.stage_reward.input_values(inputs), dtype=float)
        if not np.all(np.isfinite(input_values)):
            bad = inputs[np.flatnonzero(~np.isfinite(input_values))[0]]
            raise InvalidInputError("the stage reward's input part q(u) is not finite for "
                                    f"input {bad}", argument="stage_reward")
        problem.stage_reward.check_input_values(input_values, "stage_reward")
        n, k = len(problem.block_lengths), len(inputs)
        tree = int(sum(k**d for d in range(1, n + 1)))
        stats: dict[str, Any] = {"nodes_evaluated": 0, "nodes_reused": 0, "nodes_pruned": 0,
                 "nodes_skipped": 0,
                 "incumbent_evaluations": 0, "bound_decided": 0, "exact_solves": 0,
                 "approximate_evaluations": 0, "tree_size": tree, "levels": n}
        stats.update(self._select_path(problem))
        dist = CountingDistance(self._distance)
        self._sups = {}
        root = self._root(problem, state_set, dist)

        best_seq, best, incumbent_levels = None, -np.inf, None
        complete: list[Level] = []
        if self.prune:
            # On the kernel path a small tree is evaluated whole faster than an
            # incumbent is found; from INCUMBENT_MIN_TREE nodes on the greedy dive
            # and the shifted previous plan each pay for themselves in pruning.
            large = self._active is None or tree >= INCUMBENT_MIN_TREE
            start = self._warm_sequence(problem, warm_start)
            if start is not None and (large or warm_start is not None):
                best, incumbent_levels = self._follow(problem, root, start, dist, stats)
                best_seq = start
            if large and (start is None or self._active is not None):
                # with a warm start the greedy dive suffices (a beam costs more than
                # it saves in closed loop); from scratch the beam finds a better one
                width = self.beam_width if start is None else 1
                seq, value, path, complete = self._greedy(problem, root, dist, stats, width)
                if not self._kernel_rewards:
                    # rewards scored in batches (a distance like the SOCP may depend on
                    # the batch, the distance bounds decide some): predicted again
                    complete = []
                if value > best:
                    best_seq, best, incumbent_levels = seq, value, path
        levels = [root]
        self._incumbent_seq = None if best_seq is None else np.asarray(best_seq)
        for depth in range(n):
            if depth < len(complete):
                levels.append(self._reuse(problem, levels[-1], complete[depth], depth, best,
                                          stats))
            else:
                levels.append(self._expand(problem, levels[-1], depth, dist, best, stats))
            if len(levels[-1].acc) == 0:
                break
        leaves = levels[-1]
        if len(leaves.acc) and leaves.paths.shape[1] == n:
            # the first sequence (in the input set's order) that ties with the best
            # value, of the leaves and the incumbent: every other sequence within the
            # band survived the cuts above
            top = max(best, float(np.max(leaves.acc)))
            tied = np.flatnonzero(leaves.acc >= top - tie_band(top))
            keep_incumbent = (best_seq is not None and best >= top - tie_band(top)
                              and (not tied.size
                                   or tuple(best_seq) <= tuple(leaves.paths[tied[0]])))
            if tied.size and not keep_incumbent:
                best_seq, best = leaves.paths[tied[0]], float(leaves.acc[tied[0]])
        stats["exact_solves"] += dist.count
        if not self._distance_exact:
            stats["approximate_evaluations"] += stats["exact_solves"]
            stats["exact_solves"] = 0
        decisions = np.asarray(best_seq, dtype=int)
        indices = np.repeat(decisions, problem.block_lengths)
        self._previous = indices
        u = inputs[indices]
        predicted = (path_sets(levels, decisions)
                     or (incumbent_levels and path_sets(incumbent_levels, decisions))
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

    def _warm_sequence(self, problem: PlanningProblem, warm_start: object | None
                       ) -> np.ndarray | None:
        """The decisions (one index per block) of the first incumbent, or ``None``."""
        n, k = problem.horizon, len(input_set(problem))
        starts = list(problem.block_starts)
        if warm_start is not None:
            as_float_array(warm_start, "warm_start")  # a ragged list: typed, naming it
            seq = np.asarray(warm_start)
            if seq.shape != (n,) or not np.issubdtype(seq.dtype, np.integer) or \
                    np.any(seq < 0) or np.any(seq >= k):
                raise InvalidInputError(f"warm_start must be {n} indices into the input set",
                                        argument='warm_start')
            return seq[starts]
        if self.warm_start and self._previous is not None and len(self._previous) == n and \
                np.all(self._previous < k):
            return np.concatenate([self._previous[1:], self._previous[-1:]])[starts]
        return None
