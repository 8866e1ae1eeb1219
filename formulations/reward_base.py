"""The set-reward contract (:class:`SetReward`) and its algebra: sums and positive multiples.

A stochastic stage reward ``g(f, u)`` of one density ``f`` becomes, for a set of
densities ``S``, the set ``{ g(f, u) : f ∈ S }``; the controller uses its infimum
(the max–min principle of Hekler et al. [1]_, Sec. IV). Rewards are *batched*:
they score many predicted sets (a whole level of the planner's tree) in one numpy
call. A reward splits as ``g(S, u) = r(S) + q(u)``: :meth:`SetReward.state_values`
gives ``r`` and :meth:`SetReward.input_values` gives ``q``; a reward asks a
*distance function* ``distance(centers, shapes, wall) -> (B,)`` for the ellipsoids
it needs (distances are the solvers' job).

``r1 + r2`` and ``w * r`` (``w > 0``) are :class:`SumReward` objects,

    (Σⱼ wⱼ rⱼ)(S) = Σⱼ wⱼ rⱼ(S),

and the same for the input parts. Each part takes its own worst member (the
worst case of each term). The declared bounds add (``sup Σ wⱼ rⱼ ≤ Σ wⱼ sup rⱼ``),
cheap bounds add when every part gives them, and the sum states itself
symbolically when every part does. The rewards themselves are in
:mod:`formulations.rewards` and :mod:`formulations.navigation_rewards`.

References
----------
.. [1] A. Hekler, D. Lyons, B. Noack and U. D. Hanebeck, "Nonlinear model predictive
   control considering stochastic and systematic uncertainties with sets of
   densities", Proc. IEEE International Conference on Control Applications (CCA),
   2010.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from setnmpc.errors import InvalidInputError, InvalidTypeError
from setnmpc.validation import as_real

from .reward_forms import symbolic_form, symbolic_input_form
from .symbolic_rewards import NotSymbolic
from .wall_base import Wall

if TYPE_CHECKING:
    import casadi as ca

__all__ = ["DistanceFunction", "RewardBoundError", "SetReward", "SumReward"]

#: ``distance(centers (B, k), shapes (B, k, k), wall) -> distances (B,)``.
DistanceFunction = Callable[[np.ndarray, np.ndarray, Wall], np.ndarray]


class RewardBoundError(InvalidInputError):
    """A reward scored a set (or an input) above the bound it declares.

    The tree planners prune with :attr:`SetReward.state_sup` and
    :attr:`SetReward.input_sup`; a value above them would make the pruning cut the
    optimum, so it is an error in the reward, not a result.

    Attributes
    ----------
    reward : str
        The reward's class name.
    bound : float
        The declared bound.
    value : float
        The largest value that exceeds it.
    """

    def __init__(self, message: str, *, reward: str, bound: float, value: float,
                 argument: str | None = None) -> None:
        super().__init__(message, argument=argument)
        self.reward, self.bound, self.value = reward, bound, value


class SetReward(ABC):
    """Base class of batched set rewards ``g(S, u) = r(S) + q(u)``.

    Subclasses implement :meth:`state_values`; :meth:`input_values` defaults to 0.
    :attr:`state_sup` and :attr:`input_sup` are upper bounds of ``r`` and ``q`` over
    all sets and inputs that a reward may declare; the planner's branch and bound
    uses them to prune (the default ``+inf``, no bound, disables pruning, which is
    always correct) and checks them on every set it evaluates
    (:meth:`check_state_values`).
    """

    #: ``sup_S r(S)``: no set scores higher.
    state_sup: float = np.inf
    #: ``sup_u q(u)``: no input scores higher.
    input_sup: float = np.inf
    #: The numeric methods :meth:`symbolic` restates: a subclass that overrides one
    #: of them without restating :meth:`symbolic` is scored numerically by the
    #: planners (``formulations.reward_forms.symbolic_mismatch``).
    symbolic_mirrors: tuple[str, ...] = ("state_values",)
    #: numpy defers ``w * reward`` to :meth:`__rmul__` instead of broadcasting.
    __array_ufunc__ = None

    # -- time and the reward algebra ----------------------------------------------
    @property
    def time_varying(self) -> bool:
        """Whether the state reward depends on the plant's time (a moving wall); ``False``."""
        return False

    def at_time(self, time: float) -> SetReward:
        """The reward of the sets predicted for the plant's step ``time``.

        Rewards that measure moving walls (:class:`formulations.MovingWall`) return
        a copy with every wall fixed at that time; the base class (and any reward
        that does not change with time) returns itself, so time-invariant problems
        score the very same objects as before. The input part ``q`` and the
        declared bounds do not change with time.

        Parameters
        ----------
        time : float
            The plant's step (``PlanningProblem.time + i`` for the ``i``-th set).

        Returns
        -------
        SetReward
            ``self``.

        Raises
        ------
        InvalidTypeError
            If ``time`` is not a number (``argument="time"``).
        """
        as_real(time, "time")
        return self

    def obstacles(self) -> tuple[tuple[Wall, tuple[int, ...]], ...]:
        """The walls the reward measures and the state coordinates measured against each.

        :meth:`formulations.PlanningProblem.check_initial_set` asks for them; none here.

        Returns
        -------
        tuple of (Wall, tuple of int)
            ``()``.
        """
        return ()

    def __add__(self, other: object) -> SetReward:
        """``self + other``: a :class:`SumReward`."""
        return SumReward((self, other))  # type: ignore[arg-type]  # checked there

    def __radd__(self, other: object) -> SetReward:
        """``other + self``; ``0 + self`` is ``self`` (so ``sum(rewards)`` works)."""
        if isinstance(other, (int, float)) and not isinstance(other, bool) and other == 0:
            return self
        return SumReward((other, self))  # type: ignore[arg-type]  # checked there

    def __mul__(self, weight: object) -> SetReward:
        """``self * w`` (``w > 0``): a :class:`SumReward` of one part."""
        return SumReward((self,), (weight,))  # type: ignore[arg-type]  # checked there

    def __rmul__(self, weight: object) -> SetReward:
        """``w * self``, as :meth:`__mul__`."""
        return self.__mul__(weight)

    def check_state_values(self, values: np.ndarray, argument: str = "stage_reward") -> None:
        """Raise unless every ``r(S) ≤ state_sup`` (up to round-off).

        Parameters
        ----------
        values : numpy.ndarray
            State rewards of evaluated sets.
        argument : str
            Where the reward sits (``"stage_reward"``, ``"terminal_reward"``).

        Raises
        ------
        RewardBoundError
            Naming the reward, its bound and the offending value.
        """
        _check_sup(self, values, float(self.state_sup), "state_sup", argument)

    def check_input_values(self, values: np.ndarray, argument: str = "stage_reward") -> None:
        """Raise unless every ``q(u) ≤ input_sup`` (up to round-off).

        Parameters
        ----------
        values : numpy.ndarray
            Input rewards ``q(u)`` of the inputs a planner may apply.
        argument : str
            Where the reward sits (``"stage_reward"``).

        Raises
        ------
        RewardBoundError
            Naming the reward, its bound and the offending value.
        """
        _check_sup(self, values, float(self.input_sup), "input_sup", argument)

    @abstractmethod
    def state_values(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     distance: DistanceFunction) -> np.ndarray:
        """``r(Sᵦ)`` for the sets ``(E(cᵦ, Xᵦ), Cᵦ)``.

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres ``cᵦ`` of the mean sets.
        shapes : numpy.ndarray, shape (B, n, n)
            Shapes ``Xᵦ`` of the mean sets.
        covs : numpy.ndarray, shape (B, n, n)
            Covariances ``Cᵦ``.
        distance : DistanceFunction
            ``distance(centers (B, k), shapes (B, k, k), wall) -> (B,)``, the distance
            from each ellipsoid to a wall (exact, or an approximation).

        Returns
        -------
        numpy.ndarray, shape (B,)
            The state part ``r`` of the reward of each set.
        """

    def input_values(self, inputs: np.ndarray) -> np.ndarray:
        """``q(uᵦ)`` for a batch of inputs; zero unless a subclass says otherwise.

        Parameters
        ----------
        inputs : numpy.ndarray, shape (B, nu)
            The inputs, one per row.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The input part ``q`` of the reward of each input.
        """
        return np.zeros(len(inputs))

    def approach_state(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray
                       ) -> np.ndarray | None:
        """What a set tells of the reward every later set can reach, or ``None``.

        A reward that declares how fast what it reads can change per step (the
        wall-following reward's ``formulations.reach.WallApproach``) returns
        one row per set here; :meth:`state_sup_after` turns a row into a bound of
        the reward ``j`` steps later and :meth:`check_approach` checks a step
        against the declaration. The base class declares nothing: the planner
        bounds every later step by :attr:`state_sup`.

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres ``cᵦ`` of the mean sets.
        shapes : numpy.ndarray, shape (B, n, n)
            Shapes ``Xᵦ`` of the mean sets.
        covs : numpy.ndarray, shape (B, n, n)
            Covariances ``Cᵦ``.

        Returns
        -------
        numpy.ndarray, shape (B, m), or None
            The rows; ``None`` when the reward declares no rate.
        """
        return None

    def state_sup_after(self, state: np.ndarray, steps: int) -> np.ndarray:
        """Upper bounds of ``r`` over every set ``j = 1 … steps`` steps after ``state``.

        Parameters
        ----------
        state : numpy.ndarray, shape (B, m)
            :meth:`approach_state` rows.
        steps : int
            The last ``j`` (``≥ 1``).

        Returns
        -------
        numpy.ndarray, shape (B, steps)
            Column ``j − 1`` bounds ``r`` ``j`` steps later, at most :attr:`state_sup`;
            the base class returns :attr:`state_sup` everywhere.
        """
        return np.full((len(state), steps), float(self.state_sup))

    def check_approach(self, parent: np.ndarray, child: np.ndarray,
                       argument: str = "stage_reward") -> None:
        """Raise ``RewardBoundError`` unless each step keeps the declared rates.

        The base class declares none, so every step passes.

        Parameters
        ----------
        parent, child : numpy.ndarray, shape (B, m)
            :meth:`approach_state` rows of each step's first and second set.
        argument : str
            The argument the reward was passed as.
        """
        return None

    def state_bounds(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     lower: DistanceFunction, upper: DistanceFunction
                     ) -> tuple[np.ndarray, np.ndarray] | None:
        """Cheap bounds ``r_lo ≤ r ≤ r_hi`` from distance bounds, or ``None`` if unknown.

        The base class knows none; the planner's branch and bound then computes
        the exact values.

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres ``cᵦ`` of the mean sets.
        shapes : numpy.ndarray, shape (B, n, n)
            Shapes ``Xᵦ`` of the mean sets.
        covs : numpy.ndarray, shape (B, n, n)
            Covariances ``Cᵦ``.
        lower, upper : DistanceFunction
            Distance functions that bound the exact distance from below and above
            (for instance the bounding ball and the sampled boundary).

        Returns
        -------
        tuple of numpy.ndarray, shape (B,), or None
            ``(r_lo, r_hi)``, or ``None`` when the reward cannot bound itself.
        """
        return None

    def symbolic(self, center: ca.SX, shape: ca.SX, cov: ca.SX) -> ca.SX:
        """``r(S)`` as a CasADi expression of the set's centre, shape and covariance.

        Compiled planners use it (``formulations.symbolic_rewards``); when it
        raises, planners fall back to :meth:`state_values`. The base class has no
        symbolic form. A reward whose :attr:`time_varying` is true also takes a
        keyword ``time`` (a CasADi symbol: the plant's step), and planners pass it;
        planners call it through ``formulations.reward_forms.symbolic_form``,
        which refuses a form inherited past an override of :attr:`symbolic_mirrors`.

        Parameters
        ----------
        center : casadi.SX, shape (n, 1)
            Centre ``c`` of the mean set.
        shape : casadi.SX, shape (n, n)
            Shape ``X`` of the mean set.
        cov : casadi.SX, shape (n, n)
            Covariance ``C``.

        Returns
        -------
        casadi.SX
            The scalar ``r(S)``.

        Raises
        ------
        NotSymbolic
            With the reason, when the reward has no exact symbolic form.
        """
        raise NotSymbolic(f"{type(self).__name__} does not state itself symbolically "
                          "(no symbolic() method)")

    def tight_direction(self, center: np.ndarray) -> np.ndarray | None:
        """The state direction along which a structured set should be bounded tightly.

        Planners bound a structured mean set by one ellipsoid
        (``PlanningProblem.planning_set``); a reward that depends mostly on one
        direction (a wall's normal) names it here. The base class names none
        (the trace-optimal ellipsoid is used).

        Parameters
        ----------
        center : numpy.ndarray, shape (n,)
            The set's centre.

        Returns
        -------
        numpy.ndarray, shape (n,), or None
            A direction, or ``None``.
        """
        return None

    def symbolic_input(self, u: ca.SX) -> ca.SX | float:
        """``q(u)`` as a CasADi expression: zero unless overridden.

        Parameters
        ----------
        u : casadi.SX, shape (nu, 1)
            The input.

        Returns
        -------
        casadi.SX or float
            The scalar ``q(u)``; ``0.0`` when the class keeps the zero
            :meth:`input_values`.

        Raises
        ------
        NotSymbolic
            When a subclass overrides :meth:`input_values` but not this method.
        """
        if type(self).input_values is SetReward.input_values:
            return 0.0
        raise NotSymbolic(f"{type(self).__name__} overrides input_values but not "
                          "symbolic_input")


def _check_sup(reward: SetReward, values: np.ndarray, bound: float, name: str,
               argument: str) -> None:
    if bound == np.inf or values.size == 0:
        return
    top = float(np.max(values))
    if top > bound + 1e-9 * max(1.0, abs(bound)):
        kind = type(reward).__name__
        raise RewardBoundError(f"{argument} ({kind}) scored {top!r}, above its declared "
                               f"{name} = {bound!r}: the planner's pruning would be wrong",
                               reward=kind, bound=bound, value=top, argument=argument)



def _weight(weight: object) -> float:
    if isinstance(weight, (bool, np.bool_)) or not isinstance(
            weight, (int, float, np.integer, np.floating)):
        raise InvalidTypeError(f"a reward can be multiplied by a number only, got "
                               f"{type(weight).__name__}", argument="weight")
    w = float(weight)
    if not np.isfinite(w) or w <= 0:
        raise InvalidInputError(f"a reward's weight must be finite and > 0, got {weight!r}",
                                argument="weight")
    return w


def _required(reward: SetReward) -> int:
    need = getattr(reward, "required_dim", None)
    return int(need()) if need is not None else 0


@dataclass(frozen=True)
class SumReward(SetReward):
    """``r(S) = Σⱼ wⱼ rⱼ(S)``, ``q(u) = Σⱼ wⱼ qⱼ(u)``, ``wⱼ > 0``: ``r1 + r2``, ``w * r``.

    Nested sums are flattened (``2 * (r1 + r2)`` is ``2 r1 + 2 r2``).
    ``state_sup``/``input_sup`` are ``Σⱼ wⱼ sup`` of the parts' (``inf`` when one has
    none); :meth:`state_bounds` adds the parts' bounds when every part gives them;
    :meth:`symbolic` is the weighted sum of the parts' forms when every part has one
    (else ``NotSymbolic`` naming the part); ``required_dim`` is the largest of
    the parts'. A part that reads a state coordinate the model lacks is refused by
    :class:`~formulations.PlanningProblem`, naming the part.

    Parameters
    ----------
    parts : tuple of SetReward
        At least one reward.
    weights : tuple of float, optional
        ``wⱼ``, finite and ``> 0``, one per part (default all 1).

    Raises
    ------
    InvalidTypeError
        If a part is not a :class:`SetReward` (``argument="other"``) or a weight not a
        number (``argument="weight"``).
    InvalidInputError
        If a weight is not finite and ``> 0`` (``argument="weight"``), no part is given
        or the weights do not match the parts (``argument="parts"``).
    """

    parts: tuple[SetReward, ...]
    weights: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        try:
            items = list(self.parts)
        except TypeError as err:
            raise InvalidTypeError("parts must be a sequence of SetReward objects",
                                   argument="parts") from err
        weights = [1.0] * len(items) if self.weights is None else list(self.weights)
        if not items or len(weights) != len(items):
            raise InvalidInputError(f"a reward sum needs at least one part and one weight per "
                                    f"part, got {len(items)} parts and {len(weights)} weights",
                                    argument="parts")
        flat: list[SetReward] = []
        scale: list[float] = []
        for part, weight in zip(items, weights, strict=True):
            if not isinstance(part, SetReward):
                raise InvalidTypeError(f"a reward sum needs SetReward operands, got "
                                       f"{type(part).__name__}", argument="other")
            w = _weight(weight)
            if isinstance(part, SumReward):
                flat.extend(part.parts)
                scale.extend(w * v for v in part.weight_values)
            else:
                flat.append(part)
                scale.append(w)
        object.__setattr__(self, "parts", tuple(flat))
        object.__setattr__(self, "weights", tuple(scale))

    @property
    def weight_values(self) -> tuple[float, ...]:
        """``(w₁, …)``, one per part."""
        return cast(tuple, self.weights)

    @property
    def state_sup(self) -> float:  # type: ignore[override]
        """``Σⱼ wⱼ sup rⱼ``."""
        return float(sum(w * float(p.state_sup) for p, w in self._terms()))

    @property
    def input_sup(self) -> float:  # type: ignore[override]
        """``Σⱼ wⱼ sup qⱼ``."""
        return float(sum(w * float(p.input_sup) for p, w in self._terms()))

    def _terms(self) -> zip[tuple[SetReward, float]]:
        return zip(self.parts, self.weight_values, strict=True)

    @property
    def time_varying(self) -> bool:
        """Whether a part changes with time."""
        return any(p.time_varying for p in self.parts)

    def at_time(self, time: float) -> SetReward:
        """The sum of the parts at the plant's step ``time`` (``self`` if none changes).

        Parameters
        ----------
        time : float
            The plant's step.

        Returns
        -------
        SetReward
            The sum at that time.

        Raises
        ------
        InvalidTypeError
            If ``time`` is not a number (``argument="time"``).
        """
        as_real(time, "time")
        if not self.time_varying:
            return self
        return SumReward(tuple(p.at_time(time) for p in self.parts), self.weights)

    def obstacles(self) -> tuple[tuple[Wall, tuple[int, ...]], ...]:
        """The parts' walls, in order.

        Returns
        -------
        tuple of (Wall, tuple of int)
            Every part's :meth:`~SetReward.obstacles`.
        """
        return tuple(w for p in self.parts for w in p.obstacles())

    def required_dim(self) -> int:
        """The largest ``required_dim`` of the parts (0 for parts that state none).

        Returns
        -------
        int
            The smallest state dimension every part can read.
        """
        return max(_required(p) for p in self.parts)

    def tight_direction(self, center: np.ndarray) -> np.ndarray | None:
        """The first part's direction that is not ``None``.

        Parameters
        ----------
        center : numpy.ndarray, shape (n,)
            The set's centre.

        Returns
        -------
        numpy.ndarray or None
            A direction, or ``None``.
        """
        for part in self.parts:
            direction = part.tight_direction(center)
            if direction is not None:
                return direction
        return None

    def state_values(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     distance: DistanceFunction) -> np.ndarray:
        """``Σⱼ wⱼ rⱼ(Sᵦ)``.

        Parameters
        ----------
        centers, shapes, covs : numpy.ndarray
            The sets, ``(B, n)``, ``(B, n, n)``, ``(B, n, n)``.
        distance : DistanceFunction
            Handed to every part.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The weighted sum of the parts' state rewards.
        """
        total = np.zeros(len(centers))
        for part, w in self._terms():
            total = total + w * np.asarray(part.state_values(centers, shapes, covs, distance),
                                           dtype=float)
        return total

    def input_values(self, inputs: np.ndarray) -> np.ndarray:
        """``Σⱼ wⱼ qⱼ(uᵦ)``.

        Parameters
        ----------
        inputs : numpy.ndarray, shape (B, nu)
            The inputs.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The weighted sum of the parts' input rewards.
        """
        total = np.zeros(len(inputs))
        for part, w in self._terms():
            total = total + w * np.asarray(part.input_values(inputs), dtype=float)
        return total

    def state_bounds(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     lower: DistanceFunction, upper: DistanceFunction
                     ) -> tuple[np.ndarray, np.ndarray] | None:
        """``(Σⱼ wⱼ lo_j, Σⱼ wⱼ hi_j)`` when every part bounds itself, else ``None``.

        Parameters
        ----------
        centers, shapes, covs : numpy.ndarray
            The sets.
        lower, upper : DistanceFunction
            Distance bounds handed to every part.

        Returns
        -------
        tuple of numpy.ndarray, or None
            The summed bounds.
        """
        lo = np.zeros(len(centers))
        hi = np.zeros(len(centers))
        for part, w in self._terms():
            bounds = part.state_bounds(centers, shapes, covs, lower, upper)
            if bounds is None:
                return None
            lo, hi = lo + w * bounds[0], hi + w * bounds[1]
        return lo, hi

    def symbolic(self, center: ca.SX, shape: ca.SX, cov: ca.SX, *,
                 time: ca.SX | float | None = None) -> ca.SX:
        """``Σⱼ wⱼ rⱼ`` as one CasADi expression (each part through ``symbolic_form``).

        Parameters
        ----------
        center, shape, cov : casadi.SX
            The set's symbols.
        time : casadi.SX or float, optional
            The plant's step, for parts that change with time.

        Returns
        -------
        casadi.SX
            ``r(S)``.

        Raises
        ------
        NotSymbolic
            Naming the first part without a symbolic form and its reason.
        """
        total = None
        for j, (part, w) in enumerate(self._terms()):
            try:
                term = symbolic_form(part, center, shape, cov, time)
            except NotSymbolic as err:
                raise NotSymbolic(f"part {j} of the sum ({type(part).__name__}): "
                                  f"{err.reason}") from err
            term = term if w == 1.0 else w * term
            total = term if total is None else total + term
        return cast("ca.SX", total)  # a sum has at least one part

    def symbolic_input(self, u: ca.SX) -> ca.SX | float:
        """``Σⱼ wⱼ qⱼ(u)`` as a CasADi expression.

        Parameters
        ----------
        u : casadi.SX
            The input.

        Returns
        -------
        casadi.SX or float
            ``q(u)``.

        Raises
        ------
        NotSymbolic
            Naming the part without one.
        """
        total: ca.SX | float = 0.0
        for j, (part, w) in enumerate(self._terms()):
            try:
                total = total + w * symbolic_input_form(part, u)
            except NotSymbolic as err:
                raise NotSymbolic(f"part {j} of the sum ({type(part).__name__}): "
                                  f"{err.reason}") from err
        return total
