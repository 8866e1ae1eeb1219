"""Set rewards: a stage reward of one density lifted to a set by its worst member.

A stochastic stage reward ``g(f, u)`` of one density ``f`` becomes, for a set of
densities ``S``, the set ``{ g(f, u) : f ∈ S }``; the controller uses its infimum
(the max–min principle of Hekler et al. [1]_, Sec. IV). Rewards here are
*batched*: they score many predicted sets (a whole level of the planner's tree) in
one numpy call.

A reward splits as ``g(S, u) = r(S) + q(u)``: :meth:`formulations.SetReward.state_values` gives
``r`` and :meth:`SetReward.input_values` gives ``q``. Distances to walls are not
computed here (that is the solvers' job): a reward asks a *distance function*
``distance(centers, shapes, wall) -> (B,)`` for the ellipsoids it needs. The contract
:class:`SetReward`, its sums and multiples are in :mod:`formulations.reward_base`
(re-exported here).

References
----------
.. [1] A. Hekler, D. Lyons, B. Noack and U. D. Hanebeck, "Nonlinear model predictive
   control considering stochastic and systematic uncertainties with sets of
   densities", Proc. IEEE International Conference on Control Applications (CCA),
   2010.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal, cast

import numpy as np

from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError
from setnmpc.linearization import axis_points_batch, minkowski_trace_batch
from setnmpc.validation import as_float_array, as_indices, as_int, as_real, check_finite

from . import symbolic_rewards as sym
from .geometry import HALFSPACE, HYPERPLANE
from .moving import is_moving, wall_at
from .reach import WallApproach, signed_distances
from .reward_base import DistanceFunction as DistanceFunction
from .reward_base import RewardBoundError as RewardBoundError
from .reward_base import SetReward as SetReward
from .reward_forms import overridden_past
from .symbolic_rewards import NotSymbolic
from .wall_base import Wall

if TYPE_CHECKING:
    import casadi as ca


def wall_depths(centers: np.ndarray, shapes: np.ndarray, wall: Wall) -> np.ndarray:
    """Penetration depths ``δ ≥ 0`` of ellipsoids ``E(cᵦ, Xᵦ)`` into a wall's half-spaces.

    With ``σ = √(nᵀXn)`` and gap ``g = nᵀc − b``, a half-space member ``{nᵀy ≤ b}``
    gives ``δ = max(0, σ − g)`` — how far ``E`` must move along ``n`` to clear it,
    the negative of the signed distance ``g − σ`` — and a hyperplane ``{nᵀy = b}``
    gives ``δ = max(0, σ − |g|)``; a union takes its deepest member. Members
    without a closed form (segments, polygons) count 0.

    Parameters
    ----------
    centers : numpy.ndarray, shape (B, k)
        Centres ``cᵦ``.
    shapes : numpy.ndarray, shape (B, k, k)
        PSD shapes ``Xᵦ``.
    wall : Wall
        The wall.

    Returns
    -------
    numpy.ndarray, shape (B,)
        ``δᵦ`` (0 where the ellipsoid is apart from every half-space member).

    Raises
    ------
    InvalidTypeError
        If ``wall`` is not a formulations wall or an array holds no numbers.
    DimensionError
        If ``centers`` is not ``(B, k)`` and ``shapes`` ``(B, k, k)`` with ``k`` the
        wall's dimension.
    InvalidInputError
        If an array holds NaN or inf.
    """
    if not isinstance(wall, Wall):
        raise InvalidTypeError(f"wall must be a formulations Wall, got {type(wall).__name__}",
                               argument="wall")
    c = check_finite(as_float_array(centers, "centers"), "centers")
    x = check_finite(as_float_array(shapes, "shapes"), "shapes")
    k = wall.dim
    if c.ndim != 2 or c.shape[1] != k or x.shape != (c.shape[0], k, k):
        raise DimensionError(f"centers must have shape (B, {k}) and shapes (B, {k}, {k}) for a "
                             f"{k}-D wall, got {np.shape(centers)} and {np.shape(shapes)}",
                             argument="centers")
    return _depths(c, x, wall)


def _depths(centers: np.ndarray, shapes: np.ndarray, wall: Wall) -> np.ndarray:
    """:func:`wall_depths` on arrays the reward has checked (its hot path)."""
    out = np.zeros(len(centers))
    for member in wall.members:
        caps = member.capabilities
        if not {HALFSPACE, HYPERPLANE} & caps:
            continue
        # a "halfspace" or "hyperplane" wall has the attributes normal and offset
        normal = np.asarray(cast(Any, member).normal, dtype=float)
        sigma = np.sqrt(np.maximum(np.einsum("i,bij,j->b", normal, shapes, normal), 0.0))
        gap = centers @ normal - float(cast(Any, member).offset)
        if HALFSPACE not in caps:
            gap = np.abs(gap)
        out = np.maximum(out, sigma - gap)
    return out


def measured_positions(centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                       indices: tuple[int, ...], use: str = "set", kappa: float = 0.0
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Position ellipsoids ``Pos·E ⊕ E(0, κ² C_pos)`` of a batch of sets.

    The projection ``E(P c, P X Pᵀ)`` onto ``indices`` of the mean set
    (``use="set"``) or of its centre alone (``use="mean"``, shape 0), enlarged by the
    κ-σ ellipse of the covariance with the trace-optimal outer sum when ``kappa > 0``.

    Parameters
    ----------
    centers : numpy.ndarray, shape (B, n)
        Centres ``cᵦ``.
    shapes : numpy.ndarray, shape (B, n, n)
        Mean-set shapes ``Xᵦ``.
    covs : numpy.ndarray, shape (B, n, n)
        Covariances ``Cᵦ``.
    indices : tuple of int
        The position coordinates (checked by the reward).
    use : {"set", "mean"}
        Which ellipsoid is measured.
    kappa : float
        ``κ ≥ 0``.

    Returns
    -------
    centers : numpy.ndarray, shape (B, k)
    shapes : numpy.ndarray, shape (B, k, k)
    """
    idx = np.asarray(indices)
    block = (slice(None), idx[:, None], idx[None, :])
    pos_c = centers[:, idx]
    if use == "mean":
        pos_x = np.zeros((len(centers), idx.size, idx.size))
    else:
        pos_x = shapes[block]
    if kappa > 0:
        pos_x = minkowski_trace_batch(pos_x, kappa**2 * covs[block])
    return pos_c, pos_x


@dataclass(frozen=True)
class WallFollowingReward(SetReward):
    """The wall-following reward of Hekler et al. (2010), eq. 18, on the worst member.

    ``g(S) = −( d̃(S, W)² + α·|φ̂ − φ_wall| )`` where ``d(S, W)`` is the distance
    between the position projection of the measured ellipsoid and the wall ``W``
    and ``d̃ = d`` when ``d ≥ s`` (the safety distance). Below ``s``:

    * ``penalty="flat"`` (the paper): ``d̃ = C``. Once every candidate sequence
      violates, all score the same and the planner cannot tell which one recovers.
    * ``penalty="graded"`` (default): ``d̃ = C + (s − d) + δ``, so deeper violations
      score worse and the planner steers out. ``δ`` is the measured ellipsoid's
      penetration depth into the wall (:func:`wall_depths`; 0 while it is apart),
      so the grading goes on once the set overlaps the wall, where ``d = 0``
      for every candidate: the planner still prefers the sequence that overlaps
      least. Walls without a closed-form depth (segments, polygons) grade only down to
      contact.

    ``heading_cap`` (radians, optional) scores a centre heading with
    ``|φ̂ − φ_wall| > φ_max`` like a violation, ``d̃ = C + (|φ̂ − φ_wall| − φ_max)``
    (graded) or ``C`` (flat), so the planner does not turn towards the wall
    further than it could recover from.

    Which ellipsoid is measured:

    * ``use="set"`` — the mean set ``E(c, X)``; its distance is the worst member's,
      ``d(S, W) = min_{m ∈ E} d(m, W)``. As in the paper, the max–min principle is
      applied to the member distance (the safety measure, a reward "larger is
      safer"), and eq. 18 is then evaluated at that worst-case distance.
    * ``use="mean"`` — the centre point only (what an EKF-based controller uses).
    * ``kappa > 0`` adds a stochastic margin: the measured ellipsoid is enlarged by
      the κ-σ ellipse of the covariance, ``E ⊕ E(0, κ² C_pos)`` (trace-optimal
      outer sum; exact for ``use="mean"``, where it shrinks the point's distance by
      ``κ √(nᵀ C n)`` on a half-plane). ``kappa = 0`` reproduces the paper.

    Parameters
    ----------
    wall : object
        The wall ``W`` handed to the distance function (a ``formulations`` wall).
    safety_distance : float
        ``s`` (the paper: 0.05 m).
    alpha : float
        Heading weight ``α``; about 2·10⁻³ with ``N = 3`` makes the robot settle
        near the safety distance, so the constraint is active.
    position_indices : tuple of int
        State coordinates of the position (``Pos``); integers, distinct (a float
        raises instead of being truncated).
    heading_index : int or None
        State coordinate of the heading ``φ`` (``None``: no heading term).
    wall_heading : float
        ``φ_wall``, the heading along the wall.
    penalty : {"graded", "flat"}
        The penalty below the safety distance (see above).
    penalty_value : float
        ``C``; must exceed ``s``.
    heading_cap : float or None
        ``φ_max`` in radians, ``> 0``.
    use : {"set", "mean"}
        Which ellipsoid is measured (see above).
    kappa : float
        Stochastic margin in standard deviations, ``>= 0``.
    approach : WallApproach or None
        Declared per-step rates of the approach to the wall
        (``formulations.reach``): with them the planners bound what a node's
        subtree can still collect by how close to ``s`` its sets can come in the
        steps left, instead of ``−s²`` per step (:meth:`state_sup_after`), and
        check every step they evaluate against them. ``None`` (default): no rate,
        the bound ``−s²``. Left out of the ``repr`` (it changes no reward).

    Raises
    ------
    ValueError
        If a number is negative or not finite, ``penalty_value <= safety_distance``,
        ``penalty`` or ``use`` is not one of its values, ``heading_cap <= 0``, or
        ``position_indices`` is empty, negative or repeats an index.
    TypeError
        If ``position_indices`` or ``heading_index`` holds a non-integer.
    """

    symbolic_mirrors = ("state_values", "from_distances", "measured_ellipsoids",
                        "_heading_excess")

    wall: Wall
    safety_distance: float
    alpha: float = 2e-3
    position_indices: tuple[int, ...] = (0, 1)
    heading_index: int | None = 2
    wall_heading: float = 0.0
    penalty: Literal["graded", "flat"] = "graded"
    penalty_value: float = 1.0
    heading_cap: float | None = None
    use: Literal["set", "mean"] = "set"
    kappa: float = 0.0
    approach: WallApproach | None = field(default=None, repr=False)
    _approach_bounds: bool = field(default=False, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.wall, Wall):
            raise InvalidTypeError(f"wall must be a formulations Wall, got "
                                   f"{type(self.wall).__name__}", argument="wall")
        for name in ("safety_distance", "alpha", "kappa"):
            as_real(getattr(self, name), name, minimum=0.0)
        for name in ("penalty_value", "wall_heading"):
            as_real(getattr(self, name), name)
        if self.penalty_value <= self.safety_distance:
            raise InvalidInputError("penalty_value C must exceed safety_distance",
                                    argument='penalty_value')
        if self.penalty not in ("graded", "flat"):
            raise InvalidInputError(f"penalty must be 'graded' or 'flat', got {self.penalty!r}",
                                    argument='penalty')
        if self.use not in ("set", "mean"):
            raise InvalidInputError(f"use must be 'set' or 'mean', got {self.use!r}",
                                    argument='use')
        if self.heading_cap is not None:
            as_real(self.heading_cap, "heading_cap", minimum=0.0, strict=True)
        # integers only: (0.7, 1.2) must not become (0, 1)
        object.__setattr__(self, "position_indices",
                           as_indices(self.position_indices, "position_indices"))
        if len(self.position_indices) != self.wall.dim:
            raise DimensionError(f"position_indices has {len(self.position_indices)} entries, "
                                 f"but the wall is {self.wall.dim}-D",
                                 argument="position_indices")
        if self.heading_index is not None:
            object.__setattr__(self, "heading_index",
                               as_int(self.heading_index, "heading_index", minimum=0))
        if self.approach is not None and not isinstance(self.approach, WallApproach):
            raise InvalidTypeError("approach must be a WallApproach or None, got "
                                   f"{type(self.approach).__name__}", argument="approach")
        # whether the declared rates bound this reward (fixed per instance and class)
        object.__setattr__(self, "_approach_bounds", self.approach is not None
                           and not self.time_varying
                           and overridden_past(self, "state_sup") is None)

    # -- the pieces ------------------------------------------------------------
    @property
    def state_sup(self) -> float:  # type: ignore[override]
        """``−s²``: the best a set can score (at the safety distance, heading along the wall).

        ``inf`` (no bound: the planner does not prune with it) for a subclass that
        overrides a numeric form (``from_distances``, …) and not this bound: ``−s²``
        bounds this class's reward, not necessarily the subclass's.
        """
        if overridden_past(self, "state_sup") is not None:
            return np.inf
        return -float(self.safety_distance) ** 2

    @property
    def input_sup(self) -> float:  # type: ignore[override]
        """The reward has no input term."""
        return 0.0

    def approach_state(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray
                       ) -> np.ndarray | None:
        """``(ς, δ)`` per set: signed distance to the wall and heading deviation.

        ``ς`` is the measured ellipsoid's signed distance and ``δ`` the centre
        heading's deviation ``|φ̂ − φ_wall|`` (NaN without a heading). ``None``
        without an ``approach``, for a moving wall, a wall member with no
        closed-form distance, or a subclass that overrides a numeric form and not
        :attr:`state_sup` (the bound is this class's).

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
        numpy.ndarray, shape (B, 2), or None
            The rows (``formulations.reach.signed_distances`` and ``δ``).
        """
        if not self._approach_bounds:
            return None
        if self.kappa > 0:
            pos_c, pos_x = self.measured_ellipsoids(centers, shapes, covs)
            sigma = signed_distances(pos_c, pos_x, self.wall)
        else:  # the projection is linear: measured along the wall normals in place
            sigma = signed_distances(centers, np.zeros_like(shapes) if self.use == "mean"
                                     else shapes, self.wall, self.position_indices)
        if sigma is None:
            return None
        dev = np.full(len(centers), np.nan) if self.heading_index is None else \
            np.abs(centers[:, self.heading_index] - float(self.wall_heading))
        return np.stack([sigma, dev], axis=1)

    def state_sup_after(self, state: np.ndarray, steps: int) -> np.ndarray:
        """The bounds of ``formulations.reach.WallApproach.sup_after`` (at most ``−s²``).

        Parameters
        ----------
        state : numpy.ndarray, shape (B, 2)
            :meth:`approach_state` rows.
        steps : int
            The last ``j`` (``≥ 1``).

        Returns
        -------
        numpy.ndarray, shape (B, steps)
            Column ``j − 1``: ``max(−max(s, ς_lo)², −C²) − α max(0, δ − jω)``, or
            ``−s²`` without an ``approach``.
        """
        if self.approach is None:
            return super().state_sup_after(state, steps)
        return self.approach.sup_after(state, steps, self.safety_distance,
                                       self.penalty_value, self.alpha)

    def check_approach(self, parent: np.ndarray, child: np.ndarray,
                       argument: str = "stage_reward") -> None:
        """Raise ``RewardBoundError`` where a step breaks the declared ``approach``.

        Parameters
        ----------
        parent, child : numpy.ndarray, shape (B, 2)
            :meth:`approach_state` rows of each step's first and second set.
        argument : str
            The argument the reward was passed as.
        """
        if self.approach is not None:
            self.approach.check(parent, child, type(self).__name__, argument)

    def required_dim(self) -> int:
        """Smallest state dimension that has every coordinate this reward reads.

        Returns
        -------
        int
            One more than the largest of ``position_indices`` and ``heading_index``.
        """
        idx = list(self.position_indices)
        if self.heading_index is not None:
            idx.append(self.heading_index)
        return max(idx) + 1

    def tight_direction(self, center: np.ndarray) -> np.ndarray | None:
        """The wall's normal in state coordinates for half-plane and line walls.

        Parameters
        ----------
        center : numpy.ndarray, shape (n,)
            The set's centre.

        Returns
        -------
        numpy.ndarray, shape (n,), or None
            ``n`` at ``position_indices`` (zero elsewhere); ``None`` for other walls.
        """
        normal = getattr(self.wall, "normal", None)
        if normal is None:
            return None
        out = np.zeros(np.shape(center)[0])
        out[list(self.position_indices)] = normal
        return out

    def measured_ellipsoids(self, centers: np.ndarray, shapes: np.ndarray,
                            covs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The position ellipsoids whose distance to the wall the reward measures.

        The projection onto ``position_indices`` of the mean set (``use="set"``) or
        of its centre (``use="mean"``), enlarged by ``E(0, κ² C_pos)`` when
        ``kappa > 0`` (trace-optimal outer sum).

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
        centers : numpy.ndarray, shape (B, k)
            Centres of the position ellipsoids (``k = len(position_indices)``).
        shapes : numpy.ndarray, shape (B, k, k)
            Their shapes.
        """
        return measured_positions(centers, shapes, covs, self.position_indices, self.use,
                                  self.kappa)

    def _heading_excess(self, centers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.heading_index is None:
            zero = np.zeros(len(centers))
            return zero, zero
        dev = np.abs(centers[:, self.heading_index] - self.wall_heading)
        cap = np.inf if self.heading_cap is None else self.heading_cap
        return dev, np.maximum(dev - cap, 0.0)

    def from_distances(self, distances: np.ndarray, centers: np.ndarray,
                       depths: np.ndarray | None = None) -> np.ndarray:
        """``r = −(d̃² + α|φ̂ − φ_wall|)`` from distances ``d`` and set centres.

        A NaN distance gives a NaN reward, which planners and
        :meth:`PlanningProblem.evaluate` report as an error.

        Parameters
        ----------
        distances : array_like, shape (B,)
            The distances ``d(S, W)`` of the measured ellipsoids.
        centers : numpy.ndarray, shape (B, n)
            Centres of the mean sets (their heading coordinate gives ``φ̂``).
        depths : array_like, shape (B,), optional
            Penetration depths ``δ`` of the measured ellipsoids (:func:`wall_depths`),
            added to the graded penalty (with the exact distance ``δ > 0`` exactly
            where ``d = 0``; an exact method's round-off above 0 does not hide it);
            ``None`` for 0.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The rewards, with the penalty ``d̃`` wherever ``d < s`` or the heading
            exceeds ``heading_cap``.
        """
        d = np.asarray(distances, dtype=float)
        dev, excess = self._heading_excess(centers)
        s, big = float(self.safety_distance), float(self.penalty_value)
        violation = (d < s) | (excess > 0)
        if self.penalty == "flat":
            d_pen = np.full_like(d, big)
        else:
            d_pen = big + np.maximum(s - d, 0.0) + excess
            if depths is not None:
                d_pen = d_pen + np.maximum(np.asarray(depths, dtype=float), 0.0)
        d_eff = np.where(violation, d_pen, d)
        return -(d_eff**2 + self.alpha * dev)

    @property
    def time_varying(self) -> bool:
        """Whether the wall has a moving member (:class:`formulations.MovingWall`)."""
        return is_moving(self.wall)

    def at_time(self, time: float) -> SetReward:
        """The reward with its wall fixed at the plant's step ``time`` (``self`` if fixed).

        Parameters
        ----------
        time : float
            The plant's step.

        Returns
        -------
        SetReward
            ``dataclasses.replace(self, wall=wall_at(self.wall, time))`` or ``self``.

        Raises
        ------
        InvalidTypeError
            If ``time`` is not a number (``argument="time"``).
        """
        as_real(time, "time")
        if not self.time_varying:
            return self
        return replace(self, wall=wall_at(self.wall, time))

    def obstacles(self) -> tuple[tuple[Wall, tuple[int, ...]], ...]:
        """``((wall, position_indices),)``.

        Returns
        -------
        tuple of (Wall, tuple of int)
            The reward's wall and position coordinates.
        """
        return ((self.wall, self.position_indices),)

    def symbolic(self, center: ca.SX, shape: ca.SX, cov: ca.SX, *,
                 time: ca.SX | float | None = None) -> ca.SX:
        """:meth:`from_distances` of the exact wall distance, as one CasADi expression.

        Parameters
        ----------
        center : casadi.SX, shape (n, 1)
            Centre ``c`` of the mean set.
        shape : casadi.SX, shape (n, n)
            Shape ``X`` of the mean set.
        cov : casadi.SX, shape (n, n)
            Covariance ``C``.
        time : casadi.SX or float, optional
            The plant's step at which moving wall members are measured (``None``:
            time 0, the walls as given).

        Returns
        -------
        casadi.SX
            The scalar reward ``r(S)``.

        Raises
        ------
        NotSymbolic
            For a wall with no closed-form distance here: anything but half-planes,
            lines, 2-D segments and 2-D polygons (the edge method) and unions of them.
        """
        import casadi as ca

        idx = self.position_indices
        pos_c = sym.select(center, idx)
        pos_x = ca.SX.zeros(len(idx), len(idx)) if self.use == "mean" else sym.select(shape, idx)
        if self.kappa > 0:
            pos_x = sym.minkowski_trace(pos_x, self.kappa**2 * sym.select(cov, idx))
        d = sym.wall_distance(pos_c, pos_x, self.wall, time)
        depth = sym.wall_depth(pos_c, pos_x, self.wall, time)
        if self.heading_index is None:
            dev = excess = ca.SX(0.0)
        else:
            dev = ca.fabs(center[self.heading_index] - float(self.wall_heading))
            excess = (ca.SX(0.0) if self.heading_cap is None
                      else ca.fmax(dev - float(self.heading_cap), 0.0))
        s, big = float(self.safety_distance), float(self.penalty_value)
        violation = ca.logic_or(d < s, excess > 0)
        d_pen = big if self.penalty == "flat" else big + ca.fmax(s - d, 0.0) + excess + depth
        d_eff = ca.if_else(violation, d_pen, d)
        return -(d_eff**2 + float(self.alpha) * dev)

    def state_values(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     distance: DistanceFunction) -> np.ndarray:
        """``r(S)`` with the worst member's distance from ``distance``.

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
            :meth:`from_distances` of the distances of :meth:`measured_ellipsoids`.
        """
        pos_c, pos_x = self.measured_ellipsoids(centers, shapes, covs)
        return self.from_distances(distance(pos_c, pos_x, self.wall), centers,
                                   _depths(pos_c, pos_x, self.wall))

    def state_bounds(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     lower: DistanceFunction, upper: DistanceFunction
                     ) -> tuple[np.ndarray, np.ndarray] | None:
        """Bounds of ``r`` from ``d_lo ≤ d ≤ d_hi`` (e.g. bounding ball and sampled boundary).

        ``r`` as a function of ``d`` rises up to ``d = s`` and falls after it, so
        over ``[d_lo, d_hi]`` its minimum is at an end and its maximum at an end or
        at ``s``. ``None`` (no bounds) for a subclass that overrides a numeric form
        (``from_distances``, …) and not this method: the shape argument is this
        class's.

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
        r_lo, r_hi : numpy.ndarray, shape (B,)
            Lower and upper bounds of :meth:`state_values` with the exact distance.
        """
        if overridden_past(self, "state_bounds") is not None:
            return None
        pos_c, pos_x = self.measured_ellipsoids(centers, shapes, covs)
        d_lo = np.maximum(lower(pos_c, pos_x, self.wall), 0.0)
        d_hi = np.maximum(upper(pos_c, pos_x, self.wall), d_lo)
        # a positive depth means the exact distance, and so d_lo, is 0
        r_lo_end = self.from_distances(d_lo, centers, _depths(pos_c, pos_x, self.wall))
        r_hi_end = self.from_distances(d_hi, centers)
        s = float(self.safety_distance)
        peak = self.from_distances(np.clip(np.full_like(d_lo, s), d_lo, d_hi), centers)
        return np.minimum(r_lo_end, r_hi_end), np.maximum(np.maximum(r_lo_end, r_hi_end), peak)


@dataclass(frozen=True)
class WorstMemberReward(SetReward):
    """Lift any reward of one density ``N(m, C)`` to a set by its worst member.

    ``r(S) = min_{m ∈ M} member_reward(m, C)`` over the members whose means ``M``
    are the axis points of the mean set (``points_per_axis`` per semi-axis, both
    signs, and the centre). For a reward that is concave in the mean, or monotone
    along the principal axes, the minimum is attained on these points; in general it
    is an upper estimate of the infimum that tightens as ``points_per_axis`` grows.

    Parameters
    ----------
    member_reward : callable
        ``member_reward(means (K, n), cov (n, n)) -> (K,)``.
    points_per_axis : int
        Axis points per semi-axis, ``>= 1``.
    state_sup : float
        An upper bound of ``member_reward`` (``inf`` if unknown).

    Raises
    ------
    InvalidTypeError
        If ``member_reward`` is not callable or ``points_per_axis`` not an integer.
    InvalidInputError
        If ``points_per_axis < 1``.
    """

    member_reward: Callable[[np.ndarray, np.ndarray], np.ndarray]
    points_per_axis: int = 3
    state_sup: float = np.inf

    def __post_init__(self) -> None:
        if not callable(self.member_reward):
            raise InvalidTypeError("member_reward must be callable, got "
                                   f"{type(self.member_reward).__name__}",
                                   argument="member_reward")
        # 0 would score the centre only: not a worst member of the set
        object.__setattr__(self, "points_per_axis",
                           as_int(self.points_per_axis, "points_per_axis", minimum=1))
        sup = self.state_sup
        if not (sup == np.inf or (isinstance(sup, (int, float, np.integer, np.floating))
                                  and not isinstance(sup, bool) and np.isfinite(sup))):
            raise InvalidInputError(f"state_sup must be a finite number or inf, got {sup!r}",
                                    argument="state_sup")

    def symbolic(self, center: ca.SX, shape: ca.SX, cov: ca.SX) -> ca.SX:
        """Not available: ``member_reward`` is a Python callable.

        Parameters
        ----------
        center : casadi.SX, shape (n, 1)
            Centre ``c`` of the mean set.
        shape : casadi.SX, shape (n, n)
            Shape ``X`` of the mean set.
        cov : casadi.SX, shape (n, n)
            Covariance ``C``.

        Raises
        ------
        NotSymbolic
            Always.
        """
        raise NotSymbolic("WorstMemberReward wraps a Python callable (member_reward), "
                          "which has no CasADi form")

    def state_values(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                     distance: DistanceFunction) -> np.ndarray:
        """``min`` of the member reward over the axis points of each mean set.

        Parameters
        ----------
        centers : numpy.ndarray, shape (B, n)
            Centres ``cᵦ`` of the mean sets.
        shapes : numpy.ndarray, shape (B, n, n)
            Shapes ``Xᵦ`` of the mean sets.
        covs : numpy.ndarray, shape (B, n, n)
            Covariances ``Cᵦ``.
        distance : DistanceFunction
            Unused (the member reward needs no wall distance); part of the
            :class:`SetReward` signature.

        Returns
        -------
        numpy.ndarray, shape (B,)
            The worst member reward of each set.

        Raises
        ------
        ValueError
            If ``member_reward`` does not return one non-NaN value per mean.
        """
        pts = axis_points_batch(centers, shapes, self.points_per_axis).points
        out = np.empty(len(centers))
        for b in range(len(centers)):  # a user callable: one call per set, not per point
            vals = np.asarray(self.member_reward(pts[b], covs[b]), dtype=float)
            if vals.shape != (pts.shape[1],) or not np.all(np.isfinite(vals)):
                raise InvalidInputError("member_reward must return one finite value per mean",
                                        argument='member_reward')
            out[b] = vals.min()
        return out
