r"""How fast a set can approach a wall: a declared per-step rate and the bounds it gives.

The tree planners cut a node when what its subtree can still collect cannot make
it the plan. With only :attr:`SetReward.state_sup` that is ``−s²`` per remaining
step for the wall-following reward, whatever the node: a set 8 cm from the wall
(``s = 5`` cm) is credited with reaching ``s`` at the very next step, so nothing
is cut. A :class:`WallApproach`, declared on the reward next to ``state_sup``,
says how fast the two things the reward reads can move per step:

* the centre heading ``φ̂`` by at most ``ω`` (``turn``), and
* the worst member's signed distance to the wall ``ς`` (:func:`signed_distances`)
  falls by at most ``v·sin(min(|φ̂⁺ − φ_wall|, π/2)) + g``: the centre walks at
  most ``v`` (``speed``) per step along its heading, so towards the wall by the
  sine of the new heading against the wall's, and the measured ellipsoid's
  half-width along the normal grows by at most ``g`` (``spread``). Without a
  ``turn`` (or a heading) the fall is at most ``v + g``.

Every step the planner evaluates is checked against the declaration
(:meth:`WallApproach.check`, a :class:`formulations.rewards.RewardBoundError`
otherwise), as every evaluated value is checked against ``state_sup``.

Bound after ``j`` steps (:meth:`WallApproach.sup_after`). From a set with ``ς_t``
and heading deviation ``δ_t = |φ̂_t − φ_wall|``, any set ``j ≥ 1`` steps later has

.. math::

    δ_{t+j} ≥ \max(0, δ_t − jω), \qquad
    ς_{t+j} ≥ ς_t − \sum_{i=1}^{j} \bigl(v \sin\min(δ_t + iω, π/2) + g\bigr) =: ς_{lo},

because ``δ_{t+i} ≤ δ_t + iω`` and ``sin`` rises on ``[0, π/2]``. The reward
(eq. 18, :class:`formulations.rewards.WallFollowingReward`) of a set with distance
``d = max(0, ς)`` is ``−(d̃² + α δ)``: without a violation ``d̃ = d ≥ max(s, ς_{lo})``;
with one (``d < s`` or the heading beyond its cap) ``d̃ ≥ C`` (the penalty value;
graded penalties only add). So

.. math::

    r(S_{t+j}) ≤ \max\bigl(−\max(s, ς_{lo})^2, −C^2\bigr) − α \max(0, δ_t − jω)
    ≤ −s^2 = \sup r,

which is admissible: it never cuts a subtree that holds a better sequence. The
rates enter inflated by a relative ``1e-9`` (and ``1e-12`` absolute), the same
slack the check grants, and the bound by ``1e-9`` relative, so round-off in the
kernel's distance cannot put a set above it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, cast

import numpy as np

from setnmpc.validation import as_real

from .geometry import HALFSPACE, HYPERPLANE
from .reward_base import RewardBoundError
from .wall_base import Wall

#: Relative slack of the declared rates (in the check and in the bound alike).
RATE_RTOL = 1e-9
#: Absolute slack per step (metres or radians).
RATE_ATOL = 1e-12


def signed_distances(centers: np.ndarray, shapes: np.ndarray, wall: Wall,
                     indices: tuple[int, ...] | None = None) -> np.ndarray | None:
    """The worst member's signed distance ``ς`` of ellipsoids to a wall of half-planes/lines.

    ``ς = min_m ς_m`` over the wall's members, ``ς_m = g − σ`` for a half-space
    ``{nᵀy ≤ b}`` and ``|g| − σ`` for a line ``{nᵀy = b}`` (``g = nᵀPc − b``,
    ``σ = √(nᵀPXPᵀn)``, ``P`` the projection onto ``indices``), so the exact
    distance of the projected ellipsoid is ``max(0, ς)`` and its penetration depth
    ``max(0, −ς)``.

    Parameters
    ----------
    centers : numpy.ndarray, shape (B, n)
        Centres of the ellipsoids.
    shapes : numpy.ndarray, shape (B, n, n)
        Their shapes.
    wall : Wall
        The wall (``len(indices)``-dimensional).
    indices : tuple of int, optional
        The coordinates the wall lives in (default all).

    Returns
    -------
    numpy.ndarray, shape (B,), or None
        ``ς``; ``None`` when a member has no closed form (a segment, a polygon).
    """
    idx = list(range(centers.shape[1])) if indices is None else list(indices)
    out = np.full(len(centers), np.inf)
    for member in wall.members:
        caps = member.capabilities
        if not {HALFSPACE, HYPERPLANE} & caps:
            return None
        direction = np.zeros(centers.shape[1])
        direction[idx] = np.asarray(cast(Any, member).normal, dtype=float)
        sigma = np.sqrt(np.maximum((shapes @ direction) @ direction, 0.0))
        gap = centers @ direction - float(cast(Any, member).offset)
        if HALFSPACE not in caps:
            gap = np.abs(gap)
        out = np.minimum(out, gap - sigma)
    return out


@lru_cache(maxsize=64)
def _steps(steps: int, turn: float) -> tuple[np.ndarray, np.ndarray]:
    """``(jω)_{j=1…steps}`` as a row, and the upper-triangular ones whose product with a
    row of falls is their running sums."""
    turned = (np.arange(1, steps + 1) * turn)[None, :]
    running = np.triu(np.ones((steps, steps)))
    turned.flags.writeable = running.flags.writeable = False
    return turned, running


@dataclass(frozen=True)
class WallApproach:
    """Declared per-step rates of a set's approach to a wall (module docstring).

    Parameters
    ----------
    speed : float
        ``v ≥ 0``: the most the set's centre moves per step (the walking robot:
        its step length ``T``).
    spread : float
        ``g ≥ 0``: the most the measured ellipsoid's half-width along the wall's
        normal grows per step.
    turn : float or None
        ``ω ≥ 0``: the most the centre heading turns per step (the walking robot:
        ``max |u| + |d̂|``); ``None``: the centre may move ``speed`` straight at the
        wall whatever its heading.

    Raises
    ------
    ValueError
        If a rate is negative or not finite.
    """

    speed: float
    spread: float
    turn: float | None = None

    def __post_init__(self) -> None:
        for name in ("speed", "spread"):
            object.__setattr__(self, name, as_real(getattr(self, name), name, minimum=0.0))
        if self.turn is not None:
            object.__setattr__(self, "turn", as_real(self.turn, "turn", minimum=0.0))

    def _rates(self) -> tuple[float, float, float | None]:
        grow = 1.0 + RATE_RTOL
        turn = None if self.turn is None else self.turn * grow + RATE_ATOL
        return self.speed * grow, self.spread * grow + RATE_ATOL, turn

    def _fall(self, deviation: np.ndarray | None) -> np.ndarray | float:
        """The most ``ς`` may fall in a step that ends at heading deviation ``deviation``."""
        speed, spread, _ = self._rates()
        if deviation is None or self.turn is None:
            return speed + spread
        return speed * np.sin(np.minimum(deviation, np.pi / 2)) + spread

    def check(self, parent: np.ndarray, child: np.ndarray, reward: str,
              argument: str = "stage_reward") -> None:
        """Raise unless every step ``parent → child`` keeps the declared rates.

        Parameters
        ----------
        parent, child : numpy.ndarray, shape (B, 2)
            ``(ς, δ)`` of each step's first and second set (:meth:`WallFollowingReward.
            approach_state`); ``δ`` is NaN without a heading.
        reward : str
            The reward's class name, for the error.
        argument : str
            The argument the reward was passed as.

        Raises
        ------
        RewardBoundError
            Naming the largest excess, when a step turns or approaches faster.
        """
        if len(child) == 0:
            return
        _, _, turn = self._rates()
        dev = None if np.isnan(child[0, 1]) else child[:, 1]
        fall = parent[:, 0] - child[:, 0]
        excess = fall - self._fall(dev)
        if dev is not None and turn is not None:
            # |δ⁺ − δ| ≤ |φ̂⁺ − φ̂|: a turn beyond ω shows in the deviations
            excess = np.maximum(excess, np.abs(child[:, 1] - parent[:, 1]) - turn)
        worst = int(np.argmax(excess))
        if excess[worst] > 0:
            raise RewardBoundError(
                f"{argument} ({reward}): a step approached the wall by {fall[worst]!r} or "
                f"turned faster than its declared WallApproach {self!r}: the planner's "
                "pruning would be wrong", reward=reward, bound=float(fall[worst] -
                                                                      excess[worst]),
                value=float(fall[worst]), argument=argument)

    def sup_after(self, state: np.ndarray, steps: int, safety_distance: float,
                  penalty_value: float, alpha: float) -> np.ndarray:
        """Upper bounds of the wall-following reward ``j = 1 … steps`` steps after ``state``.

        Parameters
        ----------
        state : numpy.ndarray, shape (B, 2)
            ``(ς_t, δ_t)`` of the sets (``δ`` NaN without a heading).
        steps : int
            The last ``j`` (``≥ 1``).
        safety_distance, penalty_value, alpha : float
            ``s``, ``C`` and ``α`` of the reward.

        Returns
        -------
        numpy.ndarray, shape (B, steps)
            Column ``j − 1``: ``max(−max(s, ς_lo)², −C²) − α max(0, δ_t − jω)``
            (module docstring), raised by ``1e-9`` relative and at most ``−s²``.
        """
        sigma, dev = state[:, :1], state[:, 1:]
        speed, spread, turn = self._rates()
        heading = turn is not None and bool(len(dev)) and not np.isnan(dev[0, 0])
        s, big = float(safety_distance), float(penalty_value)
        turned, running = _steps(steps, 0.0 if turn is None else turn)
        if heading:
            fall = speed * np.sin(np.minimum(dev + turned, np.pi / 2)) + spread
        else:
            fall = np.full((1, steps), speed + spread)
        low = np.maximum(sigma - fall @ running, s)
        bound = -(low * low)
        if sigma.size and float(sigma.max()) > big:  # a violation (d̃ ≥ C) may score higher
            bound = np.maximum(bound, -big**2)
        if heading:
            bound -= alpha * np.maximum(dev - turned, 0.0)
        # every bound is negative: raise it by RATE_RTOL of itself, at most to −s²
        return np.minimum(bound * (1.0 - RATE_RTOL), -s**2)
