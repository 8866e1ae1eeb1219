"""Rewards stated as CasADi expressions of the set: the form compiled planners use.

A set reward ``r(S)`` of ``S = (E(c, X), C)`` that can state itself symbolically
returns one scalar CasADi expression of the symbols ``c`` (centre, ``(n, 1)``),
``X`` (mean-set shape, ``(n, n)``) and ``C`` (covariance, ``(n, n)``) from
:meth:`formulations.rewards.SetReward.symbolic`. Every operation here is exact
(no iteration, no smoothing), so the expression evaluates to the batched numpy
reward up to round-off; the tests check that to 1e-9.

A reward that cannot (a user callable, a wall without a closed form) raises
:class:`NotSymbolic` with the reason; planners then use the batched numpy path and
put the reason in ``Plan.stats``.

The closed forms used (unit normal ``n``, offset ``b``, ``σ = √(nᵀXn)``):

* half-plane ``{nᵀy ≤ b}``: ``d = max(0, nᵀc − b − σ)``;
* line ``{nᵀy = b}``: ``d = max(0, |nᵀc − b| − σ)``;
* a union of such walls: the minimum over its members.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .geometry import HalfPlane, Line, Wall


class NotSymbolic(ValueError):
    """A reward (or its wall) has no exact symbolic form.

    Attributes
    ----------
    reason : str
        What is missing, for ``Plan.stats["fallback_reason"]``.
    """

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def symmetric(mat: ca.SX) -> ca.SX:
    """``(M + Mᵀ) / 2``."""
    return 0.5 * (mat + mat.T)


def sandwich(a: ca.SX, x: ca.SX) -> ca.SX:
    """Symmetric ``A X Aᵀ`` (as :func:`setnmpc.linearization.sandwich`)."""
    return symmetric(ca.mtimes([a, x, a.T]))


def minkowski_trace(shape1: ca.SX, shape2: ca.SX) -> ca.SX:
    """Trace-optimal outer Minkowski sum; exact ``X₁ + X₂`` when a summand is zero.

    The same branches as :func:`setnmpc.linearization.minkowski_trace_batch`.
    """
    t1 = ca.sqrt(ca.trace(shape1))
    t2 = ca.sqrt(ca.trace(shape2))
    both = ca.logic_and(t1 > 0, t2 > 0)
    p = t1 / ca.if_else(both, t2, 1.0)
    f1 = ca.if_else(both, 1.0 + 1.0 / ca.if_else(both, p, 1.0), 1.0)
    f2 = ca.if_else(both, 1.0 + p, 1.0)
    return f1 * shape1 + f2 * shape2


def wall_distance(center: ca.SX, shape: ca.SX, wall: Wall) -> ca.SX:
    """Exact ``d(E(c, X), W)`` for half-planes, lines and unions of them.

    Raises
    ------
    NotSymbolic
        For a member with no closed form here (segments and polygons: the exact
        methods for them iterate to a tolerance).
    """
    if not isinstance(wall, Wall):
        raise NotSymbolic(f"the wall is a {type(wall).__name__}, not a formulations wall")
    out = None
    for member in wall.members:
        if not isinstance(member, (HalfPlane, Line)):
            raise NotSymbolic(f"no fixed-iteration exact distance to a {type(member).__name__} "
                              "wall (only half-planes and lines have closed forms here)")
        normal = ca.DM(np.asarray(member.normal, dtype=float))
        sigma = ca.sqrt(ca.fmax(ca.bilin(shape, normal, normal), 0.0))
        gap = ca.dot(normal, center) - float(member.offset)
        if isinstance(member, Line):
            gap = ca.fabs(gap)
        dist = ca.fmax(gap - sigma, 0.0)
        out = dist if out is None else ca.fmin(out, dist)
    if out is None:
        raise NotSymbolic("the wall has no members")
    return out


def select(mat: ca.SX, indices: tuple[int, ...]) -> ca.SX:
    """The block ``M[idx, idx]`` (or ``v[idx]`` for a column)."""
    idx = list(indices)
    if mat.size2() == 1:
        return mat[idx]
    return mat[idx, idx]
