r"""Per-node bounds of what a subtree can still collect, from the rewards' declared rates.

Without a declaration the tree planners bound everything a node whose last set is
``S_t`` can still collect by the constant

    (N − t)·sup q + (N − t − 1)·sup r + sup r_T.

A reward that declares how fast what it reads can change per step
(:meth:`formulations.SetReward.approach_state`, the wall-following reward's
:class:`formulations.reach.WallApproach`) bounds its value ``j`` steps after
``S_t`` from ``S_t`` itself, so the node's bound becomes

    (N − t)·sup q + Σ_{j=1}^{N−t−1} r̄(S_t, j) + r̄_T(S_t, N − t),

``r̄(S, j)`` column ``j`` of ``reward.state_sup_after(approach_state(S), ·) ≤ sup r``: admissible
whenever every step keeps the declared rates (each reward's own proof), which
:meth:`ApproachBounds.check` tests on every step the planner evaluates.
"""

from __future__ import annotations

import numpy as np

from formulations.planning import PlanningProblem
from formulations.rewards import SetReward

#: Per node: the approach rows of the stage and of the terminal reward (``None``
#: for one that declares no rate).
States = tuple[np.ndarray | None, np.ndarray | None]


class ApproachBounds:
    """The declared rates of a problem's stage and terminal rewards (:meth:`of`)."""

    def __init__(self, stage: SetReward, terminal: SetReward, horizon: int) -> None:
        self.stage, self.terminal, self.horizon = stage, terminal, horizon
        self.sups = (float(stage.input_sup), float(stage.state_sup), float(terminal.state_sup))

    @staticmethod
    def of(problem: PlanningProblem, centers: np.ndarray, shapes: np.ndarray,
           covs: np.ndarray) -> tuple[ApproachBounds, States] | None:
        """The bounds of ``problem`` and the rows of these sets if a reward declares
        rates for them, else ``None``.

        Time-varying problems (moving walls) get none: their rewards change with the
        step.
        """
        if problem.time_varying:
            return None
        bounds = ApproachBounds(problem.stage_reward, problem.terminal, problem.horizon)
        state = bounds.states(centers, shapes, covs)
        return None if state[0] is None and state[1] is None else (bounds, state)

    def states(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray) -> States:
        """The approach rows of ``B`` sets for the stage and the terminal reward."""
        stage = self.stage.approach_state(centers, shapes, covs)
        term = stage if self.terminal is self.stage else \
            self.terminal.approach_state(centers, shapes, covs)
        return stage, term

    def check(self, parent: States, child: States) -> None:
        """Raise where a step ``parent → child`` breaks a reward's declared rates.

        Both rewards' declarations are checked on every step: the terminal reward
        bounds every node's last set, so its rates must hold on every step too.
        """
        if parent[0] is not None and child[0] is not None:
            self.stage.check_approach(parent[0], child[0], "stage_reward")
        if self.terminal is not self.stage and parent[1] is not None and child[1] is not None:
            self.terminal.check_approach(parent[1], child[1], "terminal_reward")

    def remaining(self, problem: PlanningProblem, step: int, state: States,
                  rows: int) -> np.ndarray:
        """Per row, the bound of what a node whose last set is ``S_step`` can still collect."""
        n = self.horizon
        if step >= n:
            return np.zeros(rows)
        left = n - step
        input_sup, stage_sup, term_sup = self.sups
        total = np.full(rows, left * input_sup)
        stage = None if state[0] is None else self.stage.state_sup_after(
            state[0], left if self.terminal is self.stage else left - 1)
        if left > 1:
            total += (stage[:, :left - 1].sum(axis=1) if stage is not None
                      else (left - 1) * stage_sup)
        if state[1] is None:
            total += term_sup
        else:
            total += (stage if self.terminal is self.stage and stage is not None
                      else self.terminal.state_sup_after(state[1], left))[:, left - 1]
        return total

    @staticmethod
    def take(state: States, keep: np.ndarray) -> States:
        """The rows ``keep`` of both rewards' approach rows."""
        stage = None if state[0] is None else state[0][keep]
        term = stage if state[1] is state[0] else (None if state[1] is None
                                                   else state[1][keep])
        return stage, term

    @staticmethod
    def repeat(state: States, k: int) -> States:
        """Each row ``k`` times (a parent's rows for its ``k`` children)."""
        stage = None if state[0] is None else np.repeat(state[0], k, axis=0)
        term = stage if state[1] is state[0] else (None if state[1] is None
                                                   else np.repeat(state[1], k, axis=0))
        return stage, term
