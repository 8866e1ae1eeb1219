"""Sums and positive multiples of set rewards, and the one door to a reward's symbolic form.

``r1 + r2`` is a :class:`SumReward` and ``w * r`` (``w > 0``) a :class:`ScaledReward`:

    (r₁ + r₂)(S) = r₁(S) + r₂(S),      (w r)(S) = w · r(S),

and the same for the input parts. Each part takes its own worst member, so a sum
is a lower bound of the worst member of the summed reward (the worst case of each
term; the usual multi-objective reading). The declared bounds add
(``sup (r₁ + r₂) ≤ sup r₁ + sup r₂``; ``sup w r = w sup r``), cheap bounds add when
every part gives them, and the sum states itself symbolically when every part does.

:func:`symbolic_form` is how planners ask a reward for its CasADi form: it refuses
(:class:`NotSymbolic`) a form that a subclass inherits past an override of a numeric
method the form restates (:attr:`SetReward.symbolic_mirrors`; see
:func:`symbolic_mismatch`), so a planner never scores a reward other than the one it
was given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from setnmpc.errors import InvalidInputError, InvalidTypeError

from .rewards import DistanceFunction, SetReward
from .symbolic_rewards import NotSymbolic
from .wall_base import Wall

if TYPE_CHECKING:
    import casadi as ca

__all__ = ["ScaledReward", "SumReward", "symbolic_form", "symbolic_mismatch"]


def _owner(cls: type, name: str) -> type | None:
    """The class in ``cls.__mro__`` whose body defines ``name``."""
    return next((k for k in cls.__mro__ if name in vars(k)), None)


def symbolic_mismatch(reward: SetReward) -> str | None:
    """Why ``reward``'s symbolic form is not its own, or ``None``.

    The class that defines :meth:`~SetReward.symbolic` (in the method resolution
    order) must be at least as derived as every class that defines a numeric method
    the form restates (the reward's :attr:`~SetReward.symbolic_mirrors`, e.g.
    ``from_distances`` of the wall-following reward), and likewise
    ``symbolic_input`` for ``input_values``: a subclass that overrides a numeric form
    and inherits the symbolic one would be scored by its parent's reward.

    Parameters
    ----------
    reward : SetReward
        The reward.

    Returns
    -------
    str or None
        The reason, naming the classes and the method; ``None`` when the forms agree
        by construction (or the symbolic form is the base class's, which raises).
    """
    cls = type(reward)
    pairs = [("symbolic", name) for name in getattr(reward, "symbolic_mirrors", ())]
    pairs.append(("symbolic_input", "input_values"))
    for form, numeric in pairs:
        sym_owner, num_owner = _owner(cls, form), _owner(cls, numeric)
        if sym_owner is None or num_owner is None or sym_owner is SetReward:
            continue
        if num_owner is not sym_owner and issubclass(num_owner, sym_owner):
            return (f"{cls.__name__} overrides {numeric}() (in {num_owner.__name__}) but "
                    f"inherits {form}() from {sym_owner.__name__}: that form scores "
                    f"{sym_owner.__name__}'s reward, not this one")
    return None


def symbolic_form(reward: SetReward, center: ca.SX, shape: ca.SX, cov: ca.SX,
                  time: ca.SX | float | None = None) -> ca.SX:
    """``reward.symbolic(center, shape, cov)`` (with ``time`` when the reward moves), checked.

    Parameters
    ----------
    reward : SetReward
        The reward.
    center, shape, cov : casadi.SX
        The set's symbols.
    time : casadi.SX or float, optional
        The plant's step, passed to a :attr:`~SetReward.time_varying` reward.

    Returns
    -------
    casadi.SX
        ``r(S)``.

    Raises
    ------
    NotSymbolic
        With :func:`symbolic_mismatch`'s reason, or the reward's own.
    """
    reason = symbolic_mismatch(reward)
    if reason is not None:
        raise NotSymbolic(reason)
    if reward.time_varying:
        return reward.symbolic(center, shape, cov, time=time)  # type: ignore[call-arg]
    return reward.symbolic(center, shape, cov)


def symbolic_input_form(reward: SetReward, u: ca.SX) -> ca.SX | float:
    """``reward.symbolic_input(u)``, refused as :func:`symbolic_form` refuses.

    Parameters
    ----------
    reward : SetReward
        The reward.
    u : casadi.SX
        The input.

    Returns
    -------
    casadi.SX or float
        ``q(u)``.

    Raises
    ------
    NotSymbolic
        With the reason.
    """
    reason = symbolic_mismatch(reward)
    if reason is not None:
        raise NotSymbolic(reason)
    return reward.symbolic_input(u)


def _check_part(part: object, argument: str) -> SetReward:
    if not isinstance(part, SetReward):
        raise InvalidTypeError(f"a reward sum needs SetReward operands, got "
                               f"{type(part).__name__}", argument=argument)
    return part


@dataclass(frozen=True)
class SumReward(SetReward):
    """``r(S) = Σⱼ rⱼ(S)``, ``q(u) = Σⱼ qⱼ(u)``: the sum of set rewards (``r1 + r2``).

    Nested sums are flattened. ``state_sup``/``input_sup`` are the sums of the parts'
    (``inf`` when one has none); :meth:`state_bounds` adds the parts' bounds when
    every part gives them; :meth:`symbolic` is the sum of the parts' forms when every
    part has one (else :class:`NotSymbolic` naming the part); ``required_dim`` is the
    largest of the parts'. A part that reads a state coordinate the model lacks is
    refused by :class:`~formulations.PlanningProblem`, naming the part.

    Parameters
    ----------
    parts : tuple of SetReward
        At least two rewards.

    Raises
    ------
    InvalidTypeError
        If a part is not a :class:`SetReward` (``argument="other"``).
    InvalidInputError
        If fewer than two parts are given (``argument="parts"``).
    """

    parts: tuple[SetReward, ...]


    def __post_init__(self) -> None:
        try:
            items = list(self.parts)
        except TypeError as err:
            raise InvalidTypeError("parts must be a sequence of SetReward objects",
                                   argument="parts") from err
        flat: list[SetReward] = []
        for part in items:
            part = _check_part(part, "other")
            flat.extend(part.parts if isinstance(part, SumReward) else (part,))
        if len(flat) < 2:
            raise InvalidInputError("a reward sum needs at least two parts", argument="parts")
        object.__setattr__(self, "parts", tuple(flat))

    @property
    def state_sup(self) -> float:  # type: ignore[override]
        """``Σⱼ sup rⱼ``."""
        return float(sum(float(p.state_sup) for p in self.parts))

    @property
    def input_sup(self) -> float:  # type: ignore[override]
        """``Σⱼ sup qⱼ``."""
        return float(sum(float(p.input_sup) for p in self.parts))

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
        """
        if not self.time_varying:
            return self
        return SumReward(tuple(p.at_time(time) for p in self.parts))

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
        """``Σⱼ rⱼ(Sᵦ)``.

        Parameters
        ----------
        centers, shapes, covs : numpy.ndarray
            The sets, ``(B, n)``, ``(B, n, n)``, ``(B, n, n)``.
        distance : DistanceFunction
            Handed to every part.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The sum of the parts' state rewards.
        """
        total = self.parts[0].state_values(centers, shapes, covs, distance)
        for part in self.parts[1:]:
            total = total + part.state_values(centers, shapes, covs, distance)
        return np.asarray(total, dtype=float)

    def input_values(self, inputs: np.ndarray) -> np.ndarray:
        """``Σⱼ qⱼ(uᵦ)``.

        Parameters
        ----------
        inputs : numpy.ndarray, shape (B, nu)
            The inputs.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The sum of the parts' input rewards.
        """
        total = np.zeros(len(inputs))
        for part in self.parts:
            total = total + part.input_values(inputs)
        return total

    def state_bounds(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     lower: DistanceFunction, upper: DistanceFunction
                     ) -> tuple[np.ndarray, np.ndarray] | None:
        """``(Σⱼ lo_j, Σⱼ hi_j)`` when every part bounds itself, else ``None``.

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
        for part in self.parts:
            bounds = part.state_bounds(centers, shapes, covs, lower, upper)
            if bounds is None:
                return None
            lo, hi = lo + bounds[0], hi + bounds[1]
        return lo, hi

    def symbolic(self, center: ca.SX, shape: ca.SX, cov: ca.SX, *,
                 time: ca.SX | float | None = None) -> ca.SX:
        """``Σⱼ rⱼ`` as one CasADi expression (each part through :func:`symbolic_form`).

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
        for j, part in enumerate(self.parts):
            try:
                term = symbolic_form(part, center, shape, cov, time)
            except NotSymbolic as err:
                raise NotSymbolic(f"part {j} of the sum ({type(part).__name__}): "
                                  f"{err.reason}") from err
            total = term if total is None else total + term
        return cast("ca.SX", total)  # a sum has at least two parts

    def symbolic_input(self, u: ca.SX) -> ca.SX | float:
        """``Σⱼ qⱼ(u)`` as a CasADi expression.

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
        for j, part in enumerate(self.parts):
            try:
                total = total + symbolic_input_form(part, u)
            except NotSymbolic as err:
                raise NotSymbolic(f"part {j} of the sum ({type(part).__name__}): "
                                  f"{err.reason}") from err
        return total


def _required(reward: SetReward) -> int:
    need = getattr(reward, "required_dim", None)
    return int(need()) if need is not None else 0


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


@dataclass(frozen=True)
class ScaledReward(SetReward):
    """``r(S) = w · r₀(S)``, ``q(u) = w · q₀(u)`` with ``w > 0`` (``w * r``, ``r * w``).

    A positive weight keeps the worst member the worst, so the bounds scale
    (``sup = w · sup r₀``), and the symbolic form is ``w`` times the part's.
    ``2 * (3 * r)`` is ``6 * r``.

    Parameters
    ----------
    reward : SetReward
        ``r₀``.
    weight : float
        ``w``, finite and ``> 0``.

    Raises
    ------
    InvalidTypeError
        If ``reward`` is not a :class:`SetReward` (``argument="reward"``) or
        ``weight`` is not a number (``argument="weight"``).
    InvalidInputError
        If ``weight`` is not finite or ``<= 0`` (``argument="weight"``).
    """

    reward: SetReward
    weight: float


    def __post_init__(self) -> None:
        if not isinstance(self.reward, SetReward):
            raise InvalidTypeError(f"reward must be a SetReward, got "
                                   f"{type(self.reward).__name__}", argument="reward")
        w = _weight(self.weight)
        inner = self.reward
        if isinstance(inner, ScaledReward):
            w, inner = w * inner.weight, inner.reward
        object.__setattr__(self, "reward", inner)
        object.__setattr__(self, "weight", w)

    @property
    def state_sup(self) -> float:  # type: ignore[override]
        """``w · sup r₀``."""
        return self.weight * float(self.reward.state_sup)

    @property
    def input_sup(self) -> float:  # type: ignore[override]
        """``w · sup q₀``."""
        return self.weight * float(self.reward.input_sup)

    @property
    def time_varying(self) -> bool:
        """Whether ``r₀`` changes with time."""
        return self.reward.time_varying

    def at_time(self, time: float) -> SetReward:
        """``w · r₀.at_time(time)`` (``self`` if ``r₀`` does not change).

        Parameters
        ----------
        time : float
            The plant's step.

        Returns
        -------
        SetReward
            The scaled reward at that time.
        """
        if not self.time_varying:
            return self
        return ScaledReward(self.reward.at_time(time), self.weight)

    def obstacles(self) -> tuple[tuple[Wall, tuple[int, ...]], ...]:
        """``r₀``'s walls.

        Returns
        -------
        tuple of (Wall, tuple of int)
            ``reward.obstacles()``.
        """
        return self.reward.obstacles()

    def required_dim(self) -> int:
        """``r₀``'s (0 if it states none).

        Returns
        -------
        int
            The smallest state dimension ``r₀`` can read.
        """
        return _required(self.reward)

    def tight_direction(self, center: np.ndarray) -> np.ndarray | None:
        """``r₀``'s.

        Parameters
        ----------
        center : numpy.ndarray, shape (n,)
            The set's centre.

        Returns
        -------
        numpy.ndarray or None
            ``reward.tight_direction(center)``.
        """
        return self.reward.tight_direction(center)

    def state_values(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     distance: DistanceFunction) -> np.ndarray:
        """``w · r₀(Sᵦ)``.

        Parameters
        ----------
        centers, shapes, covs : numpy.ndarray
            The sets.
        distance : DistanceFunction
            Handed to ``r₀``.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The scaled state rewards.
        """
        return self.weight * np.asarray(self.reward.state_values(centers, shapes, covs,
                                                                 distance), dtype=float)

    def input_values(self, inputs: np.ndarray) -> np.ndarray:
        """``w · q₀(uᵦ)``.

        Parameters
        ----------
        inputs : numpy.ndarray, shape (B, nu)
            The inputs.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The scaled input rewards.
        """
        return self.weight * np.asarray(self.reward.input_values(inputs), dtype=float)

    def state_bounds(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     lower: DistanceFunction, upper: DistanceFunction
                     ) -> tuple[np.ndarray, np.ndarray] | None:
        """``r₀``'s bounds times ``w`` (``None`` if it has none).

        Parameters
        ----------
        centers, shapes, covs : numpy.ndarray
            The sets.
        lower, upper : DistanceFunction
            Distance bounds handed to ``r₀``.

        Returns
        -------
        tuple of numpy.ndarray, or None
            The scaled bounds.
        """
        bounds = self.reward.state_bounds(centers, shapes, covs, lower, upper)
        if bounds is None:
            return None
        return self.weight * bounds[0], self.weight * bounds[1]

    def symbolic(self, center: ca.SX, shape: ca.SX, cov: ca.SX, *,
                 time: ca.SX | float | None = None) -> ca.SX:
        """``w · r₀`` as a CasADi expression (``r₀`` through :func:`symbolic_form`).

        Parameters
        ----------
        center, shape, cov : casadi.SX
            The set's symbols.
        time : casadi.SX or float, optional
            The plant's step.

        Returns
        -------
        casadi.SX
            ``r(S)``.

        Raises
        ------
        NotSymbolic
            With ``r₀``'s reason.
        """
        return self.weight * symbolic_form(self.reward, center, shape, cov, time)

    def symbolic_input(self, u: ca.SX) -> ca.SX | float:
        """``w · q₀(u)``.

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
            With ``r₀``'s reason.
        """
        return self.weight * symbolic_input_form(self.reward, u)
