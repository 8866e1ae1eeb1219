"""Navigation rewards: reach a goal, keep clear of obstacles — each on the worst member.

Both score the set by its worst member, exactly, and state themselves
symbolically, so the compiled planner kernel scores them, and declare the bounds
branch and bound prunes with:

* :class:`GoalReward`, ``r(S) = −w · max_{m ∈ M} ‖Pos m − g‖²``: the member of the
  mean set farthest from the goal ``g``;
* :class:`ClearanceReward`, ``r(S) = 0`` while the measured ellipsoid (mean set
  ⊕ κσ) keeps the safety distance ``s`` from every wall, the graded penalty of
  :class:`~formulations.WallFollowingReward` otherwise.

They add and scale (``goal + clearance``, ``2 * goal``;
:mod:`formulations.reward_base`). The planners predict one bounding ellipsoid
of a structured mean set (:meth:`formulations.PlanningProblem.planning_set`), so
the ellipsoid is what is scored; it contains the structured set, so the goal
reward's farthest member and the clearance's nearest are conservative for it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import KW_ONLY, dataclass, replace
from typing import TYPE_CHECKING, Literal

import numpy as np

from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError
from setnmpc.validation import as_float_array, as_indices, as_real

from . import symbolic_rewards as sym
from .geometry import Walls
from .moving import is_moving, wall_at
from .reward_forms import overridden_past
from .rewards import DistanceFunction, SetReward, _depths, measured_positions
from .wall_base import Wall

if TYPE_CHECKING:
    import casadi as ca

__all__ = ["ClearanceReward", "GoalReward", "farthest_squared_distances"]

#: Cap of the Newton iterations of ``farthest_squared_distances`` (it stops once
#: every step is below round-off; ~5–8 typical).
FARTHEST_MAX_STEPS = 60


def farthest_squared_distances(offsets: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """``max_{‖v‖≤1} ‖aᵦ + Lᵦ v‖²`` for a batch (``Lᵦ Lᵦᵀ = Pᵦ``): the farthest point of
    ``E(aᵦ, Pᵦ)`` from the origin.

    Maximising a convex quadratic over the ball (a trust-region problem) has its
    maximum on the sphere. With ``P = V Λ Vᵀ`` and ``α = Vᵀa`` strong duality gives

        max = min_{μ ≥ λ_max} h(μ),    h(μ) = μ + Σᵢ αᵢ² μ/(μ − λᵢ),

    whose minimiser solves the secular equation ``‖p(μ)‖ = 1``,
    ``pᵢ = √λᵢ αᵢ/(μ − λᵢ)`` (the maximiser ``v = p``), or is ``μ = λ_max`` in the
    hard case (``α`` orthogonal to the top axis and ``‖p(λ_max)‖ ≤ 1``). Newton's
    method on ``1 − 1/‖p(μ)‖`` (concave and increasing on ``μ > λ_max``) from
    ``μ₀ = maxᵢ (λᵢ + √λᵢ |αᵢ|)`` — a lower bound of the root, since every
    ``|pᵢ| ≤ 1`` there — rises monotonically to the root (Moré and Sorensen, 1983).
    Every ``h(μ)`` bounds the maximum from above, and ``h′ = 0`` at the root, so the
    value's error is quadratic in ``μ``'s.

    Parameters
    ----------
    offsets : numpy.ndarray, shape (B, k)
        ``aᵦ`` (the centre minus the goal).
    shapes : numpy.ndarray, shape (B, k, k)
        PSD ``Pᵦ``.

    Returns
    -------
    numpy.ndarray, shape (B,)
        The squared distances of the farthest points.
    """
    lam, vec = np.linalg.eigh(0.5 * (shapes + np.swapaxes(shapes, 1, 2)))
    lam = np.maximum(lam, 0.0)
    alpha = np.einsum("bji,bj->bi", vec, offsets)
    g2 = lam * alpha**2
    mu = np.max(lam + np.sqrt(g2), axis=1)
    for _ in range(FARTHEST_MAX_STEPS):
        den = mu[:, None] - lam
        pos = (den > 0) & (g2 > 0)
        safe = np.where(pos, den, 1.0)
        p2 = np.sum(np.where(pos, g2 / safe**2, 0.0), axis=1)
        q2 = np.sum(np.where(pos, g2 / safe**3, 0.0), axis=1)
        ok = (q2 > 0) & (p2 > 1.0)
        step = np.where(ok, p2 / np.where(ok, q2, 1.0) * (np.sqrt(p2) - 1.0), 0.0)
        step = np.maximum(step, 0.0)
        mu = mu + step
        if not np.any(step > 1e-16 * np.maximum(mu, 1e-300)):
            break
    den = mu[:, None] - lam
    ratio = np.where(lam <= 0, 1.0, np.where(den > 0, mu[:, None] / np.where(den > 0, den, 1.0),
                                             0.0))
    return mu + np.sum(alpha**2 * ratio, axis=1)


def _position(position: object, name: str = "position") -> tuple[int, ...]:
    return as_indices(position, name)


@dataclass(frozen=True)
class GoalReward(SetReward):
    """``r(S) = −w · max_{m ∈ M} ‖Pos m − g‖²``: the mean set's member farthest from the goal.

    For the ellipsoid ``M = E(c, X)`` with the position block ``P = Pos X Posᵀ`` and
    ``a = Pos c − g`` that is ``−w · max_{‖v‖≤1} ‖a + L v‖²``, ``L Lᵀ = P``
    (``farthest_squared_distances``: exact, to round-off). The covariance does not
    enter (the reward scores the means). ``state_sup = 0`` (a point at the goal).

    Parameters
    ----------
    goal : array_like, shape (k,)
        ``g``, finite.
    position : tuple of int
        The ``k`` state coordinates of the position (``Pos``), distinct integers.
    weight : float
        ``w > 0``, finite.

    Raises
    ------
    DimensionError
        If ``goal`` does not have one entry per position coordinate (``argument="goal"``).
    InvalidInputError
        If ``goal`` holds NaN/inf (``"goal"``) or ``weight`` is not finite and
        ``> 0`` (``"weight"``).
    InvalidTypeError
        If ``position`` holds a non-integer.
    """

    goal: tuple[float, ...]
    _: KW_ONLY
    position: tuple[int, ...] = (0, 1)
    weight: float = 1.0

    symbolic_mirrors = ("state_values", "values_of")

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _position(self.position))
        g = as_float_array(self.goal, "goal")
        if g.ndim != 1 or g.size != len(self.position):
            raise DimensionError(f"goal must have {len(self.position)} entries (one per "
                                 f"position coordinate {self.position}), got shape "
                                 f"{np.shape(self.goal)}", argument="goal")
        if not np.all(np.isfinite(g)):
            raise InvalidInputError(f"goal must be finite, got {g.tolist()}", argument="goal")
        object.__setattr__(self, "goal", tuple(float(v) for v in g))
        object.__setattr__(self, "weight", as_real(self.weight, "weight", minimum=0.0,
                                                   strict=True))

    @property
    def state_sup(self) -> float:  # type: ignore[override]
        """``0``: no set scores above a point at the goal.

        ``inf`` for a subclass that overrides a numeric form and not this bound.
        """
        return np.inf if overridden_past(self, "state_sup") else 0.0

    @property
    def input_sup(self) -> float:  # type: ignore[override]
        """The reward has no input term."""
        return 0.0

    def required_dim(self) -> int:
        """One more than the largest position coordinate.

        Returns
        -------
        int
            ``max(position) + 1``.
        """
        return max(self.position) + 1

    def values_of(self, centers: np.ndarray, shapes: np.ndarray) -> np.ndarray:
        """``−w · max_{m ∈ E(cᵦ, Xᵦ)} ‖Pos m − g‖²`` from the mean sets alone.

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres of the mean sets.
        shapes : numpy.ndarray, shape (B, n, n)
            Their shapes.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The rewards.
        """
        pos_c, pos_x = measured_positions(centers, shapes, shapes, self.position)
        return -self.weight * farthest_squared_distances(pos_c - np.asarray(self.goal), pos_x)

    def state_values(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     distance: DistanceFunction) -> np.ndarray:
        """:meth:`values_of` the mean sets (no wall, so ``distance`` is not used).

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres ``cᵦ`` of the mean sets.
        shapes : numpy.ndarray, shape (B, n, n)
            Shapes ``Xᵦ`` of the mean sets.
        covs : numpy.ndarray, shape (B, n, n)
            Covariances (unused).
        distance : DistanceFunction
            Unused; part of the :class:`SetReward` signature.

        Returns
        -------
        numpy.ndarray, shape (B,)
            ``r(Sᵦ)``.
        """
        return self.values_of(centers, shapes)

    def state_bounds(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     lower: DistanceFunction, upper: DistanceFunction
                     ) -> tuple[np.ndarray, np.ndarray] | None:
        """The exact value twice: it costs no distance solve (``None`` past an override).

        Parameters
        ----------
        centers, shapes, covs : numpy.ndarray
            The sets, as :meth:`state_values`.
        lower, upper : DistanceFunction
            Unused.

        Returns
        -------
        r_lo, r_hi : numpy.ndarray, shape (B,)
            Both :meth:`values_of`.
        """
        if overridden_past(self, "state_bounds"):
            return None
        value = self.values_of(centers, shapes)
        return value, value.copy()

    def symbolic(self, center: ca.SX, shape: ca.SX, cov: ca.SX, *,
                 time: ca.SX | float | None = None) -> ca.SX:
        """:meth:`values_of` as one CasADi expression (positions of 1 or 2 coordinates).

        Parameters
        ----------
        center : casadi.SX, shape (n, 1)
            Centre ``c``.
        shape : casadi.SX, shape (n, n)
            Shape ``X``.
        cov : casadi.SX, shape (n, n)
            Covariance (unused).
        time : optional
            Unused (the goal does not move).

        Returns
        -------
        casadi.SX
            ``r(S)``.

        Raises
        ------
        NotSymbolic
            For a position of more than 2 coordinates.
        """
        import casadi as ca

        pos_c = sym.select(center, self.position) - ca.DM(list(self.goal))
        return -self.weight * sym.farthest_squared_distance(pos_c, sym.select(shape,
                                                                               self.position))


@dataclass(frozen=True)
class ClearanceReward(SetReward):
    """Zero while the worst member keeps ``s`` from every wall, the graded penalty otherwise.

    With ``d`` the distance between the measured position ellipsoid (the mean set's
    projection ⊕ the κσ ellipse of the covariance, as
    :meth:`WallFollowingReward.measured_ellipsoids`) and the union of the walls (the
    minimum over them) and ``δ`` its penetration depth (:func:`wall_depths`):

        r = 0                    if d ≥ s,
        r = −(C + (s − d) + δ)²  if d < s   (``penalty="graded"``),
        r = −C²                  if d < s   (``penalty="flat"``),

    the wall-following reward's penalty branch (``WallFollowingReward.from_distances``
    without the heading term). ``state_sup = 0``. Moving walls
    (:class:`formulations.MovingWall`) are measured at the plant's time
    (:meth:`at_time`).

    Parameters
    ----------
    walls : Wall or sequence of Wall
        The obstacles (a sequence becomes a :class:`~formulations.Walls` union).
    safety_distance : float
        ``s ≥ 0``.
    penalty : {"graded", "flat"}
        The penalty below ``s``.
    kappa : float
        ``κ ≥ 0``: the stochastic margin in standard deviations.
    penalty_value : float
        ``C > s``.
    position : tuple of int
        The state coordinates of the position, one per wall dimension.
    use : {"set", "mean"}
        The mean set (default) or its centre only (an EKF-style baseline).

    Raises
    ------
    InvalidTypeError
        If ``walls`` holds something that is not a wall (``argument="walls"``).
    DimensionError
        If ``position`` does not match the walls' dimension (``"position"``).
    InvalidInputError
        For a negative or non-finite number, ``penalty_value <= safety_distance``, or an
        unknown ``penalty`` or ``use``.
    """

    walls: Wall
    safety_distance: float
    _: KW_ONLY
    penalty: Literal["graded", "flat"] = "graded"
    kappa: float = 0.0
    penalty_value: float = 1.0
    position: tuple[int, ...] = (0, 1)
    use: Literal["set", "mean"] = "set"

    symbolic_mirrors = ("state_values", "from_distances", "measured_ellipsoids")

    def __post_init__(self) -> None:
        walls = self.walls
        if not isinstance(walls, Wall):
            if isinstance(walls, (str, bytes)) or not isinstance(walls, Sequence):
                raise InvalidTypeError("walls must be a formulations Wall or a sequence of "
                                       f"them, got {type(walls).__name__}", argument="walls")
            walls = Walls(walls)
        object.__setattr__(self, "walls", walls)
        for name in ("safety_distance", "kappa"):
            object.__setattr__(self, name, as_real(getattr(self, name), name, minimum=0.0))
        object.__setattr__(self, "penalty_value", as_real(self.penalty_value, "penalty_value"))
        if self.penalty_value <= self.safety_distance:
            raise InvalidInputError("penalty_value C must exceed safety_distance",
                                    argument="penalty_value")
        if self.penalty not in ("graded", "flat"):
            raise InvalidInputError(f"penalty must be 'graded' or 'flat', got {self.penalty!r}",
                                    argument="penalty")
        if self.use not in ("set", "mean"):
            raise InvalidInputError(f"use must be 'set' or 'mean', got {self.use!r}",
                                    argument="use")
        object.__setattr__(self, "position", _position(self.position))
        if len(self.position) != walls.dim:
            raise DimensionError(f"position has {len(self.position)} coordinates, but the walls "
                                 f"are {walls.dim}-D", argument="position")

    @property
    def state_sup(self) -> float:  # type: ignore[override]
        """``0``: a set clear of every wall.

        ``inf`` for a subclass that overrides a numeric form and not this bound.
        """
        return np.inf if overridden_past(self, "state_sup") else 0.0

    @property
    def input_sup(self) -> float:  # type: ignore[override]
        """The reward has no input term."""
        return 0.0

    @property
    def time_varying(self) -> bool:
        """Whether a wall moves."""
        return is_moving(self.walls)

    def at_time(self, time: float) -> SetReward:
        """The reward with the walls fixed at the plant's step ``time`` (``self`` if fixed).

        Parameters
        ----------
        time : float
            The plant's step.

        Returns
        -------
        SetReward
            The reward at that time.

        Raises
        ------
        InvalidTypeError
            If ``time`` is not a number (``argument="time"``).
        """
        as_real(time, "time")
        if not self.time_varying:
            return self
        return replace(self, walls=wall_at(self.walls, time))

    def obstacles(self) -> tuple[tuple[Wall, tuple[int, ...]], ...]:
        """``((walls, position),)``.

        Returns
        -------
        tuple of (Wall, tuple of int)
            The union of the walls and the position coordinates.
        """
        return ((self.walls, self.position),)

    def required_dim(self) -> int:
        """One more than the largest position coordinate.

        Returns
        -------
        int
            ``max(position) + 1``.
        """
        return max(self.position) + 1

    def measured_ellipsoids(self, centers: np.ndarray, shapes: np.ndarray,
                            covs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The position ellipsoids measured (``formulations.rewards.measured_positions``).

        Parameters
        ----------
        centers, shapes, covs : numpy.ndarray
            The sets, ``(B, n)``, ``(B, n, n)``, ``(B, n, n)``.

        Returns
        -------
        centers : numpy.ndarray, shape (B, k)
        shapes : numpy.ndarray, shape (B, k, k)
        """
        return measured_positions(centers, shapes, covs, self.position, self.use, self.kappa)

    def from_distances(self, distances: np.ndarray, depths: np.ndarray | None = None
                       ) -> np.ndarray:
        """``r`` from the distances ``d`` (and depths ``δ``) of the measured ellipsoids.

        Parameters
        ----------
        distances : array_like, shape (B,)
            ``d`` to the union of the walls.
        depths : array_like, shape (B,), optional
            ``δ`` (``None`` for 0).

        Returns
        -------
        numpy.ndarray, shape (B,)
            ``0`` where ``d ≥ s``, the penalty elsewhere (a NaN distance gives NaN).
        """
        d = np.asarray(distances, dtype=float)
        s, big = float(self.safety_distance), float(self.penalty_value)
        if self.penalty == "flat":
            d_pen = np.full_like(d, big)
        else:
            d_pen = big + np.maximum(s - d, 0.0)
            if depths is not None:
                d_pen = d_pen + np.maximum(np.asarray(depths, dtype=float), 0.0)
        out = np.where(d < s, -d_pen**2, 0.0)
        return np.where(np.isnan(d), np.nan, out)

    def state_values(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     distance: DistanceFunction) -> np.ndarray:
        """:meth:`from_distances` of ``distance`` to the walls (a moving wall at time 0).

        Planners score :meth:`at_time` of the plant's step.

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres ``cᵦ`` of the mean sets.
        shapes : numpy.ndarray, shape (B, n, n)
            Shapes ``Xᵦ`` of the mean sets.
        covs : numpy.ndarray, shape (B, n, n)
            Covariances ``Cᵦ``.
        distance : DistanceFunction
            ``distance(centers (B, k), shapes (B, k, k), wall) -> (B,)``.

        Returns
        -------
        numpy.ndarray, shape (B,)
            ``r(Sᵦ)``.
        """
        pos_c, pos_x = self.measured_ellipsoids(centers, shapes, covs)
        return self.from_distances(distance(pos_c, pos_x, self.walls),
                                   _depths(pos_c, pos_x, self.walls))

    def state_bounds(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     lower: DistanceFunction, upper: DistanceFunction
                     ) -> tuple[np.ndarray, np.ndarray] | None:
        """Bounds of ``r`` from ``d_lo ≤ d ≤ d_hi``: ``r`` does not decrease with ``d``.

        ``None`` for a subclass that overrides a numeric form and not this method.

        Parameters
        ----------
        centers, shapes, covs : numpy.ndarray
            The sets, as :meth:`state_values`.
        lower, upper : DistanceFunction
            Distance functions that bound the exact distance from below and above.

        Returns
        -------
        r_lo, r_hi : numpy.ndarray, shape (B,)
            ``r(d_lo)`` (with the depth) and ``r(d_hi)``.
        """
        if overridden_past(self, "state_bounds"):
            return None
        pos_c, pos_x = self.measured_ellipsoids(centers, shapes, covs)
        d_lo = np.maximum(lower(pos_c, pos_x, self.walls), 0.0)
        d_hi = np.maximum(upper(pos_c, pos_x, self.walls), d_lo)
        # a positive depth means the exact distance, and so d_lo, is 0
        return (self.from_distances(d_lo, _depths(pos_c, pos_x, self.walls)),
                self.from_distances(d_hi))

    def symbolic(self, center: ca.SX, shape: ca.SX, cov: ca.SX, *,
                 time: ca.SX | float | None = None) -> ca.SX:
        """:meth:`from_distances` of the exact distance and depth, as one CasADi expression.

        Parameters
        ----------
        center : casadi.SX, shape (n, 1)
            Centre ``c``.
        shape : casadi.SX, shape (n, n)
            Shape ``X``.
        cov : casadi.SX, shape (n, n)
            Covariance ``C``.
        time : casadi.SX or float, optional
            The plant's step at which moving walls are measured (``None``: time 0).

        Returns
        -------
        casadi.SX
            ``r(S)``.

        Raises
        ------
        NotSymbolic
            For a wall member without a closed form (see
            ``formulations.symbolic_rewards.wall_distance``).
        """
        import casadi as ca

        pos_c, pos_x = sym.measured_position(center, shape, cov, self.position, self.use,
                                             self.kappa)
        d = sym.wall_distance(pos_c, pos_x, self.walls, time)
        s, big = float(self.safety_distance), float(self.penalty_value)
        if self.penalty == "flat":
            d_pen = ca.SX(big)
        else:
            d_pen = big + ca.fmax(s - d, 0.0) + ca.fmax(sym.wall_depth(pos_c, pos_x, self.walls,
                                                                       time), 0.0)
        return ca.if_else(d < s, -d_pen**2, 0.0)
