"""The frontier of the discrete planners' tree, and what is read back from it."""

from __future__ import annotations

import numpy as np

from formulations.planning import PlanningProblem
from setnmpc import GaussianSet

from ._level_kernel import input_set, trusted_set
from ._reach import ApproachBounds, States

Sets = tuple[np.ndarray, np.ndarray, np.ndarray]


class Level:
    """Frontier of the tree: index paths and their sets, batched (factors on demand).

    ``trail`` holds, for a level whose input is held ``b > 1`` steps, the ``b − 1``
    sets each node passed through before its own (one ``(c, X, C)`` batch per step).
    ``reach`` holds the rewards' approach rows of each node's last set
    (:mod:`solvers.planning._reach`), ``None`` when no reward declares rates.
    """

    def __init__(self, paths: np.ndarray, centers: np.ndarray, shapes: np.ndarray,
                 covs: np.ndarray, acc: np.ndarray, trail: list[Sets] | None = None,
                 reach: States | None = None) -> None:
        self.paths, self.centers, self.shapes, self.covs, self.acc = (
            paths, centers, shapes, covs, acc)
        self.trail = trail or []
        self.reach = reach
        self.factors: Sets | None = None

    def take(self, keep: np.ndarray) -> Level:
        """The rows ``keep`` (a mask or indices), with their factors if already computed."""
        level = Level(self.paths[keep], self.centers[keep], self.shapes[keep], self.covs[keep],
                      self.acc[keep], [(c[keep], x[keep], v[keep]) for c, x, v in self.trail],
                      None if self.reach is None else ApproachBounds.take(self.reach, keep))
        if self.factors is not None:
            level.factors = (self.factors[0][keep], self.factors[1][keep], self.factors[2][keep])
        return level


def count_pruned(stats: dict, pruned: int, below: int, k: int) -> None:
    """Count ``pruned`` nodes, each with the ``Σ_{j=1}^{below} k^j`` descendants it cuts."""
    stats["nodes_pruned"] += pruned
    stats["nodes_skipped"] += pruned * sum(k**j for j in range(1, below + 1))


def prefix(problem: PlanningProblem, paths: np.ndarray, row: int) -> tuple:
    """The inputs of the decisions along ``paths[row]`` (for error messages)."""
    return tuple(input_set(problem)[paths[row]].ravel().tolist())


def path_sets(levels: list[Level], decisions: np.ndarray) -> list[GaussianSet] | None:
    """The ``N + 1`` sets along ``decisions`` if the search kept that whole path, else ``None``.

    A level whose input is held ``b`` steps contributes its trail and then its node.
    """
    if len(levels) != len(decisions) + 1:
        return None
    sets: list[GaussianSet] = []
    for depth, level in enumerate(levels):
        rows = np.flatnonzero(np.all(level.paths == decisions[:depth], axis=1))
        if rows.size == 0:
            return None
        i = int(rows[0])
        sets.extend(trusted_set(c[i], x[i], v[i]) for c, x, v in level.trail)
        sets.append(trusted_set(level.centers[i], level.shapes[i], level.covs[i]))
    return sets
