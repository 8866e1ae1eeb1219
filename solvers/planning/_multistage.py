"""Robust multi-stage NMPC on a discrete input set: a scenario tree over bias values.

What a do-mpc user builds for a bounded uncertain parameter: the uncertainty is
*branched* into a few values ``d ∈ {d_1, …, d_B}`` (for a scalar bound ``[−d_max,
d_max]``: ``{0, −d_max, +d_max}``). Over the first ``r`` stages (the robust
horizon) every node branches into all values; after that each scenario keeps its
last value. Inputs are shared by all scenarios through the same node
(non-anticipativity) and may differ between nodes, so the controller can react to
what a branch would reveal (recourse). The value of a node at depth ``k`` is

    V(S) = r(S) + max_{u ∈ U} [ q(u) + A_b V(S⁺(u, b)) ],     V(S_N) = r_T(S_N),

with ``A_b`` the aggregation over the branches of that stage: the mean (equal
scenario weights, do-mpc's default objective; with a large violation penalty in
``r`` the constraint is then enforced in every branch) or the minimum (worst
case). Each branch is a point value of the systematic error, so the predicted
sets are those of the problem with ``bias_set = E(d_b, 0)``: for an EKF estimate
``(E(x̂, 0), P)`` a predicted mean and covariance per branch.

The whole tree is evaluated (``Σ_{k ≤ r} (|U| B)^k + …`` nodes; 465 for
``|U| = 5``, ``B = 3``, ``N = 3``, ``r = 1``), level by level in batches.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from formulations.planning import PlanningProblem
from formulations.rewards import DistanceFunction
from setnmpc import Ellipsoid, GaussianSet
from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError
from setnmpc.validation import as_choice, as_float_array, as_int, check_finite

from ..distance import CountingDistance, distance_function, is_exact
from ._discrete import Plan, check_tree_arguments
from ._level_kernel import KernelUnavailable, LevelKernel, input_set, level_kernel, trusted_set
from ._ties import first_best

#: Aggregations over the branches of a stage.
AGGREGATIONS = ("mean", "worst")


def branch_values(bias_set: Ellipsoid) -> np.ndarray:
    """The centre of ``E(d̂, D)`` and the ends of its principal axes.

    ``d̂`` first, then ``d̂ ∓ √λ_i v_i`` for each eigenpair of ``D`` with ``λ_i > 0``:
    ``{0, −d_max, +d_max}`` for a scalar bound ``[−d_max, d_max]``.

    Parameters
    ----------
    bias_set : Ellipsoid
        ``E(d̂, D)``, the bound of the systematic error.

    Returns
    -------
    numpy.ndarray, shape (B, nd)
        The branch values, ``B = 1 + 2 rank D`` (axes of eigenvalue below ``1e-12``
        times the largest are left out), longest axis first.

    Raises
    ------
    TypeError
        If ``bias_set`` is not an :class:`~setnmpc.Ellipsoid`.
    """
    if not isinstance(bias_set, Ellipsoid):
        raise InvalidTypeError(f"bias_set must be an Ellipsoid, got {type(bias_set).__name__}",
                               argument='bias_set')
    lam, vec = np.linalg.eigh(bias_set.shape)
    rows = [bias_set.center]
    scale = max(float(lam.max(initial=0.0)), 0.0)
    for i in np.argsort(lam)[::-1]:
        if lam[i] > 1e-12 * scale and lam[i] > 0:
            axis = np.sqrt(lam[i]) * vec[:, i]
            rows += [bias_set.center - axis, bias_set.center + axis]
    return np.array(rows)


class MultiStagePlanner:
    """Exact maximiser of a multi-stage (scenario-tree) objective over discrete inputs.

    Parameters
    ----------
    branches : array_like, shape (B, nd), optional
        The branched values of the systematic error; the first is the nominal one
        (whose branch ``Plan.inputs`` follows after the first input). Default:
        :func:`branch_values` of the problem's ``bias_set`` at each solve.
    robust_horizon : int
        ``r``: stages that branch (do-mpc's ``n_robust``; default 1; ``r ≥ N``
        branches every stage).
    aggregate : {"mean", "worst"}
        How a stage's branches are combined (default ``"mean"``, equal weights).
    distance : str or callable
        Distance method of the rewards (see :class:`DiscreteMaxMinPlanner`).

    Raises
    ------
    ValueError
        If ``robust_horizon`` is not an integer ``>= 1``, ``aggregate`` is unknown,
        ``branches`` is not a non-empty finite array, or ``distance`` names no method.

    Notes
    -----
    ``Plan.value`` is ``V(S_0)``; ``Plan.inputs`` the first input and then the
    nominal branch's best continuation (what the tree would apply if the nominal
    value were the truth); ``Plan.predicted`` the sets along it.
    """

    def __init__(self, branches: ArrayLike | None = None, robust_horizon: int = 1,
                 aggregate: str = "mean", distance: str | DistanceFunction = "auto") -> None:
        as_int(robust_horizon, "robust_horizon", minimum=1)
        as_choice(aggregate, "aggregate", tuple(AGGREGATIONS))
        self.branches: np.ndarray | None = None
        if branches is not None:
            arr = check_finite(as_float_array(branches, "branches"), "branches")
            arr = arr.reshape(-1, 1) if arr.ndim == 1 else arr
            if arr.ndim != 2 or len(arr) == 0:
                raise DimensionError("branches must be a non-empty array of shape (B, nd), "
                                     f"got shape {np.shape(branches)}", argument="branches")
            self.branches = arr
        self.robust_horizon = int(robust_horizon)
        self.aggregate = aggregate
        self.distance = distance
        self._distance = distance_function(distance)

    def reset(self) -> None:
        """Nothing is kept between solves."""

    def _branches(self, problem: PlanningProblem) -> np.ndarray:
        values = branch_values(problem.bias_set) if self.branches is None else self.branches
        if values.shape[1] != problem.model.nd:
            raise DimensionError(f"branches have {values.shape[1]} components, the model's "
                                 f"systematic error {problem.model.nd}", argument="branches")
        return values

    def solve(self, problem: PlanningProblem, state_set: GaussianSet) -> Plan:
        """The best first input of the scenario tree from ``state_set``.

        Parameters
        ----------
        problem : PlanningProblem
            Needs a discrete input set; its ``bias_set`` gives the default branches.
        state_set : GaussianSet
            The current set ``S_0``.

        Returns
        -------
        Plan
            As described in the class's Notes; ``status`` is ``"optimal"`` with an
            exact distance method, ``"approximate-distance"`` otherwise.

        Raises
        ------
        TypeError, ValueError
            For a problem without discrete inputs, a problem with move blocking
            (``blocks``; not supported here), or a state set or branches whose
            dimensions do not match the model.
        """
        t0 = time.perf_counter()
        check_tree_arguments(problem, state_set, "MultiStagePlanner")
        if problem.blocks is not None and any(b > 1 for b in problem.blocks):
            raise InvalidInputError("MultiStagePlanner does not support move blocking "
                                    f"(problem.blocks = {problem.blocks}); use "
                                    "DiscreteMaxMinPlanner", argument="problem")
        values = self._branches(problem)
        per_branch = [replace(problem, bias_set=Ellipsoid.point(v)) for v in values]
        dist = CountingDistance(self._distance)
        levels, kernel_path = self._grow(problem, per_branch, state_set)
        best_u, value, path, rows = self._backward(problem, levels, len(values), dist)
        u = input_set(problem)[path]
        predicted = [state_set] + [trusted_set(lv.c[r], lv.x[r], lv.cov[r])
                                   for lv, r in zip(levels[1:], rows, strict=True)]
        nodes = int(sum(len(lv.c) for lv in levels[1:]))
        exact = is_exact(self.distance)
        # the kernel scores each node with exact closed forms, outside ``dist``
        exact_solves = nodes if levels[-1].terminal is not None else dist.count if exact else 0
        stats = {"nodes_evaluated": nodes, "path": kernel_path,
                 "branches": len(values), "robust_horizon": self.robust_horizon,
                 "aggregate": self.aggregate, "exact_solves": exact_solves,
                 "approximate_evaluations": 0 if exact else dist.count,
                 "first_input_values": best_u.tolist(), "seconds": time.perf_counter() - t0}
        return Plan(inputs=u[:, 0] if problem.model.nu == 1 else u, value=value, stats=stats,
                    indices=path, predicted=predicted,
                    status="optimal" if exact else "approximate-distance")

    def _grow(self, problem: PlanningProblem, per_branch: list[PlanningProblem],
              state_set: GaussianSet) -> tuple[list[_Node], str]:
        """Levels of the tree, root first, and which prediction path ran.

        Children of a branching level are ordered ``(node, input, branch)``, of a
        later level ``(node, input)``, row-major. The compiled level kernel of
        :class:`DiscreteMaxMinPlanner` predicts (and, with ``distance="auto"`` and a
        symbolic reward, scores) each branch's children; the batched numpy path
        serves problems the kernel cannot express.
        """
        kernel, path = self._kernel(problem)
        bound = None if kernel is None else [kernel.bind(p) for p in per_branch]
        scored = kernel is not None and kernel.has_rewards and self.distance == "auto"
        discrete_inputs = input_set(problem)
        k_in, n_br = len(discrete_inputs), len(per_branch)
        root = _Node(state_set.center[None], state_set.mean_set.shape[None],
                     state_set.cov[None], np.full(1, -1))
        if scored:
            root.stage = kernel.reward(root.c, root.x, root.cov,  # type: ignore[union-attr]
                                       problem.time)
        levels = [root]
        for depth in range(problem.horizon):
            par = levels[-1]
            m = len(par.c)
            branching = depth < self.robust_horizon
            fan = k_in * n_br if branching else k_in
            label = (np.tile(np.arange(n_br), m * k_in) if branching
                     else np.repeat(par.label, k_in))
            child = _Node(np.empty((m * fan, par.c.shape[1])),
                          np.empty((m * fan, *par.x.shape[1:])),
                          np.empty((m * fan, *par.cov.shape[1:])), label)
            if scored:
                child.stage, child.terminal = np.empty(m * fan), np.empty(m * fan)
            for b, prob in enumerate(per_branch):
                nodes = np.arange(m) if branching else np.flatnonzero(par.label == b)
                if nodes.size == 0:
                    continue
                # rows of the children of ``nodes`` under branch b, (node, input) order
                rows = (nodes[:, None] * k_in + np.arange(k_in)[None, :]).ravel()
                rows = rows * n_br + b if branching else rows
                if kernel is None:
                    out: tuple[np.ndarray, ...] = prob.predict_step_trusted(
                        np.repeat(par.c[nodes], k_in, axis=0),
                        np.repeat(par.x[nodes], k_in, axis=0),
                        np.repeat(par.cov[nodes], k_in, axis=0),
                        np.tile(discrete_inputs, (nodes.size, 1)), depth + 1)
                else:
                    inputs = bound[b]  # type: ignore[index]
                    factors = kernel.factor(par.x[nodes], inputs)
                    out = kernel.children(par.c[nodes], par.x[nodes], par.cov[nodes], factors,
                                          depth + 1, inputs)
                child.c[rows], child.x[rows], child.cov[rows] = out[:3]
                if scored:
                    child.stage[rows], child.terminal[rows] = out[3], out[4]  # type: ignore[index]
            if not np.all(np.isfinite(child.c)) or not np.all(np.isfinite(child.x)):
                raise InvalidInputError(f"prediction failed at depth {depth + 1}: a predicted set "
                                        "is not finite")
            levels.append(child)
        return levels, path

    def _kernel(self, problem: PlanningProblem) -> tuple[LevelKernel | None, str]:
        """The compiled (or interpreted) level kernel of ``problem``, or ``None``."""
        try:
            kernel = level_kernel(problem)
        except KernelUnavailable as err:
            return None, f"batched ({err.reason})"
        return kernel, kernel.path

    def _backward(self, problem: PlanningProblem, levels: list[_Node], n_br: int,
                  dist: DistanceFunction) -> tuple[np.ndarray, float, np.ndarray, list[int]]:
        """Values by backward recursion: the root's per-input values, ``V(S_0)``, and the
        nominal path (input indices and the row of each of its sets in its level)."""
        inputs = input_set(problem)
        n, k_in = problem.horizon, len(inputs)
        q = np.asarray(problem.stage_reward.input_values(inputs), dtype=float)
        leaf = levels[n]
        value = (leaf.terminal if leaf.terminal is not None
                 else problem.terminal_at().state_values(leaf.c, leaf.x, leaf.cov, dist))
        choices: list[np.ndarray] = [np.empty(0, dtype=int)] * n
        root_q = np.empty(0)
        for depth in range(n - 1, -1, -1):
            node = levels[depth]
            m = len(node.c)
            if depth < self.robust_horizon:
                per = value.reshape(m, k_in, n_br)
                child = per.mean(axis=2) if self.aggregate == "mean" else per.min(axis=2)
            else:
                child = value.reshape(m, k_in)
            qval = child + q[None, :]
            # ties (TIE_RTOL) go to the first input in U's order
            choices[depth] = first_best(qval, axis=1)
            # S_depth against the walls at the plant's time + depth (moving walls)
            own = (node.stage if node.stage is not None
                   else problem.stage_reward_at(depth).state_values(node.c, node.x, node.cov,
                                                                    dist))
            value = own + np.take_along_axis(qval, choices[depth][:, None], axis=1)[:, 0]
            if depth == 0:
                root_q = qval[0]
        if not np.all(np.isfinite(value)):
            raise InvalidInputError("the reward returned a non-finite value in the scenario tree",
                                    argument="stage_reward")
        # the nominal branch's path: branch 0 at every branching stage
        path, rows, at = [], [], 0
        for depth in range(n):
            u = int(choices[depth][at])
            path.append(u)
            at = (at * k_in + u) * (n_br if depth < self.robust_horizon else 1)
            rows.append(at)
        return root_q, float(value[0]), np.array(path, dtype=int), rows


class _Node:
    """One level of the scenario tree: sets, branch labels, rewards once known."""

    def __init__(self, c: np.ndarray, x: np.ndarray, cov: np.ndarray, label: np.ndarray) -> None:
        self.c, self.x, self.cov, self.label = c, x, cov, label
        self.stage: np.ndarray | None = None
        self.terminal: np.ndarray | None = None
