"""What every planner returns (:class:`Plan`), the checks every tree planner shares, and
what it raises when it cannot plan.

:class:`~setnmpc.PlanningError` is defined with the other typed errors in
:mod:`setnmpc.errors` (one exception module for every layer) and re-exported here,
beside the result it stands in for.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from formulations.planning import PlanningProblem
from setnmpc import GaussianSet
from setnmpc.errors import InvalidInputError, InvalidTypeError
from setnmpc.errors import PlanningError as PlanningError

__all__ = ["Plan", "PlanningError", "check_tree_arguments"]


@dataclass
class Plan:
    """The result of a planner.

    Attributes
    ----------
    inputs : ndarray
        The best sequence, shape ``(N,)`` for scalar inputs, else ``(N, nu)``.
    value : float
        Its cumulative reward ``V``.
    stats : dict
        ``nodes_evaluated`` (predicted sets), ``nodes_pruned``, ``exact_solves``
        (exact distance evaluations), ``approximate_evaluations`` (approximate
        distances and distance bounds, counted apart), ``seconds``, plus
        planner-specific entries. The discrete planner's, over a tree of
        ``tree_size`` ``= Σ_{d=1}^{L} K^d`` nodes (``K`` inputs, ``levels`` ``= L``:
        ``N``, or the number of blocks with move blocking):

        - ``nodes_evaluated``: nodes of the search predicted (and scored), each
          once, so ``nodes_evaluated + nodes_skipped == tree_size``;
        - ``nodes_pruned``: evaluated nodes dropped by branch and bound (0 with
          ``prune=False``); ``nodes_skipped``: their descendants, never evaluated;
        - ``incumbent_evaluations``: nodes predicted by the dives that find a
          first incumbent (the shifted previous plan, the greedy dive), which the
          search evaluates again and counts in ``nodes_evaluated``;
        - ``nodes_reused``: of those, the nodes of the levels the beam dive
          predicted whole (every child of every node), which the search takes from
          the dive instead of predicting them again when the kernel scores the sets
          (bit for bit the same); they
          count in ``nodes_evaluated`` too, so the nodes predicted are
          ``nodes_evaluated + incumbent_evaluations − nodes_reused``;
        - ``bound_decided``: nodes whose reward the distance bounds fixed without
          an exact solve;
        - ``exact_solves``: exact distance evaluations (on the compiled kernel
          path, one per node it scored), of the dives and the search; 0 with an
          approximate distance or a callable, whose calls count in
          ``approximate_evaluations`` (as do the two bounds per bounded node);
        - ``path``: which of the compiled kernel, the interpreted one or the
          batched numpy path ran, and ``fallback_reason``: why not the compiled
          kernel, or ``None``.
    indices : ndarray or None
        Indices into the discrete input set, one per step (discrete planners;
        with move blocking each block's index repeated over its steps).
    predicted : list of GaussianSet
        ``S_0, …, S_N`` along the plan.
    status : str
        What the planner proved. ``"optimal"``: the value is the maximum over the
        search space (exhaustive, or branch and bound with valid bounds, with
        exact distances). The discrete planners with an approximate distance or a
        callable say ``"approximate-distance"``: optimal for the rewards that
        distance gives, not for the exact ones. The continuous planner says
        ``"locally_optimal"`` or ``"not_converged: …"``.
    """

    inputs: np.ndarray
    value: float
    stats: dict = field(default_factory=dict)
    indices: np.ndarray | None = None
    predicted: list[GaussianSet] = field(default_factory=list)
    status: str = "optimal"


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
        raise InvalidTypeError("state_set must be a GaussianSet of dimension "
                               f"{problem.model.nx}{problem.state_hint}",
                               argument='state_set')
