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
* 2-D segments and convex polygons: the edge method of
  :func:`solvers.distance_exact.edges_2d` — each vertex projected onto ``E`` by a
  fixed number of Newton steps on the secular equation, each edge by the line closed
  form where its foot lies on the edge, zero inside a polygon — with the 2 × 2
  eigendecomposition in closed form;
* a union of such walls: the minimum over its members;
* the penetration depth of the graded penalty, ``max(0, σ − (nᵀc − b))`` on a
  half-plane, ``max(0, σ − |nᵀc − b|)`` on a line, the largest over the members.
"""

from __future__ import annotations

from typing import Any, cast

import casadi as ca
import numpy as np

from setnmpc.ellipsoid import RANK_RTOL
from setnmpc.prediction.symbolic import NotSymbolic, minkowski_trace, sandwich, symmetric

from .geometry import HALFSPACE, HYPERPLANE, Wall
from .moving import MovingWall
from .polygon import PlanarView, planar_view

__all__ = ["NotSymbolic", "edges_distance", "minkowski_trace", "sandwich", "select",
           "symmetric", "wall_depth", "wall_distance"]

#: Newton steps on the secular equation of a point-to-ellipse projection: the cap of
#: the numpy ``edges`` method, which stops earlier once converged (quadratic; ~6 typical);
#: steps after convergence are zero, so the fixed count reproduces its result.
SECULAR_STEPS = 60


def _gap_and_width(center: ca.SX, shape: ca.SX, member: Wall) -> tuple[ca.SX, ca.SX]:
    """``g = nᵀc − b`` (``|g|`` for a hyperplane) and ``σ = √(nᵀXn)`` of a flat member."""
    # a "halfspace" or "hyperplane" wall has the attributes normal and offset
    normal = ca.DM(np.asarray(cast(Any, member).normal, dtype=float))
    sigma = ca.sqrt(ca.fmax(ca.bilin(shape, normal, normal), 0.0))
    gap = ca.dot(normal, center) - float(cast(Any, member).offset)
    if HALFSPACE not in member.capabilities:
        gap = ca.fabs(gap)
    return gap, sigma


def _at_time(member: Wall, center: ca.SX, time: ca.SX | float | None) -> tuple[Wall, ca.SX]:
    """``(W₀, c − t·v)`` for a moving member (``d(E(c, X), W₀ + t v) = d(E(c − t v, X), W₀)``),
    ``(member, c)`` for a fixed one; ``time=None`` is time 0."""
    if isinstance(member, MovingWall):
        if time is None:
            return member.wall, center
        return member.wall, center - time * ca.DM(member.velocity)
    return member, center


def wall_distance(center: ca.SX, shape: ca.SX, wall: Wall,
                  time: ca.SX | float | None = None) -> ca.SX:
    """Exact ``d(E(c, X), W)`` for half-planes, lines, bounded 2-D walls and unions of them.

    A moving member (:class:`formulations.MovingWall`) is measured at ``time``
    (a symbol or a number; ``None`` is time 0) by shifting the centre:
    ``d(E(c, X), W₀ + t v) = d(E(c − t v, X), W₀)``.

    Raises
    ------
    NotSymbolic
        For a member with no closed form here (anything but half-spaces,
        hyperplanes and bounded 2-D walls).
    """
    if not isinstance(wall, Wall):
        raise NotSymbolic(f"the wall is a {type(wall).__name__}, not a formulations wall")
    out = None
    for moving in wall.members:
        member, c = _at_time(moving, center, time)
        caps = member.capabilities
        if not {HALFSPACE, HYPERPLANE} & caps:
            view = planar_view(member)
            if view is None:
                raise NotSymbolic(f"no fixed-iteration exact distance to a {member.dim}-D "
                                  f"{type(member).__name__} wall (closed forms for half-spaces "
                                  "and hyperplanes, the edge method for bounded 2-D walls)")
            dist = edges_distance(c, shape, view)
            out = dist if out is None else ca.fmin(out, dist)
            continue
        gap, sigma = _gap_and_width(c, shape, member)
        dist = ca.fmax(gap - sigma, 0.0)
        out = dist if out is None else ca.fmin(out, dist)
    if out is None:
        raise NotSymbolic("the wall has no members")
    return out


def wall_depth(center: ca.SX, shape: ca.SX, wall: Wall,
               time: ca.SX | float | None = None) -> ca.SX:
    """Penetration depth of ``E(c, X)`` into ``W``, as ``formulations.rewards.wall_depths``.

    ``max(0, σ − (nᵀc − b))`` for a half-space member, ``max(0, σ − |nᵀc − b|)``
    for a hyperplane, the largest over the members; 0 for members without a closed
    form (the depth only grades the penalty, see ``WallFollowingReward``). Moving
    members are measured at ``time`` as in :func:`wall_distance`.
    """
    out = ca.SX(0.0)
    if not isinstance(wall, Wall):
        return out
    for moving in wall.members:
        member, c = _at_time(moving, center, time)
        caps = member.capabilities
        if not {HALFSPACE, HYPERPLANE} & caps:
            continue
        gap, sigma = _gap_and_width(c, shape, member)
        out = ca.fmax(out, sigma - gap)
    return out


def select(mat: ca.SX, indices: tuple[int, ...]) -> ca.SX:
    """The block ``M[idx, idx]`` (or ``v[idx]`` for a column)."""
    idx = list(indices)
    if mat.size2() == 1:
        return mat[idx]
    return mat[idx, idx]


def _eig2(shape: ca.SX) -> tuple[list[ca.SX], list[ca.SX]]:
    """Semi-axes and unit axes of a 2 × 2 PSD shape in closed form (rank cut as Ellipsoid)."""
    a, b, d = shape[0, 0], 0.5 * (shape[0, 1] + shape[1, 0]), shape[1, 1]
    mid, rad = 0.5 * (a + d), ca.sqrt((0.5 * (a - d)) ** 2 + b**2)
    top = ca.fmax(mid + rad, 0.0)
    low = ca.fmax(mid - rad, 0.0)
    cut = RANK_RTOL * top
    semi = [ca.sqrt(ca.if_else(top > cut, top, 0.0)), ca.sqrt(ca.if_else(low > cut, low, 0.0))]
    theta = 0.5 * ca.atan2(2.0 * b, a - d)
    cos, sin = ca.cos(theta), ca.sin(theta)
    return semi, [ca.vertcat(cos, sin), ca.vertcat(-sin, cos)]


_PROJECTOR: list[ca.Function] = []


def _projector() -> ca.Function:
    """``(r, s) ↦ d``: distance of a point at axis coordinates ``r`` from the ellipse
    with semi-axes ``s``, as :func:`solvers.distance_exact.project_onto_ellipsoids`
    computes it (built once per process; inlined where it is called)."""
    if _PROJECTOR:
        return _PROJECTOR[0]
    r_sym, s_sym = ca.SX.sym("r", 2), ca.SX.sym("s", 2)
    r, semi = [r_sym[0], r_sym[1]], [s_sym[0], s_sym[1]]
    pos = [s > 0 for s in semi]
    w0 = [ca.if_else(p, ri / ca.if_else(p, s, 1.0), 0.0) for p, ri, s in zip(pos, r, semi,
                                                                              strict=True)]
    outside = w0[0] ** 2 + w0[1] ** 2 > 1.0
    sr = [s * ri for s, ri in zip(semi, r, strict=True)]
    s2 = [s * s for s in semi]
    mu = ca.if_else(outside, ca.fmax(ca.fmax(ca.fabs(sr[0]) - s2[0], ca.fabs(sr[1]) - s2[1]),
                                     0.0), 0.0)
    for _ in range(SECULAR_STEPS):
        denom = [q + mu for q in s2]
        safe = [ca.if_else(p, den, 1.0) for p, den in zip(pos, denom, strict=True)]
        w = [ca.if_else(p, x / den, 0.0) for p, x, den in zip(pos, sr, safe, strict=True)]
        nw2 = w[0] ** 2 + w[1] ** 2
        nw = ca.sqrt(nw2)
        d3 = sum(ca.if_else(p, x * x / den**3, 0.0) for p, x, den in zip(pos, sr, safe,
                                                                         strict=True))
        ok = ca.logic_and(outside, ca.logic_and(d3 > 0, nw > 0))
        step = ca.if_else(ok, (1.0 - 1.0 / ca.if_else(ok, nw, 1.0)) * nw2 * nw
                          / ca.if_else(ok, d3, 1.0), 0.0)
        mu = mu + ca.fmax(step, 0.0)
    denom = [q + mu for q in s2]
    resid = [ca.if_else(ca.logic_and(p, den > 0), mu * ri / ca.if_else(den > 0, den, 1.0),
                        ca.if_else(p, 0.0, ri))
             for p, ri, den in zip(pos, r, denom, strict=True)]
    _PROJECTOR.append(ca.Function("project", [r_sym, s_sym],
                                  [ca.sqrt(resid[0] ** 2 + resid[1] ** 2)]))
    return _PROJECTOR[0]


def _vertex_distance(center: ca.SX, semi: list[ca.SX], axes: list[ca.SX],
                     point: np.ndarray) -> ca.SX:
    """``d(p, E)`` for a vertex ``p`` (axis coordinates ``r = Vᵀ(p − c)``)."""
    offset = ca.DM(point) - center
    r = ca.vertcat(*(ca.dot(v, offset) for v in axes))
    return _projector()(r, ca.vertcat(*semi))


def edges_distance(center: ca.SX, shape: ca.SX, wall: PlanarView) -> ca.SX:
    """Exact ``d(E, W)`` for a bounded 2-D wall (the module's edge method).

    Parameters
    ----------
    center, shape : casadi.SX
        ``c`` (2-vector) and ``X`` (2×2) of the ellipsoid.
    wall : PlanarView
        The wall's :func:`~formulations.polygon.planar_view`.

    Returns
    -------
    casadi.SX
        The distance: the minimum over vertex projections and edge closed forms,
        0 when a polygon contains the centre.
    """
    verts = wall.vertices
    pairs = [(int(i), int(j)) for i, j in wall.pairs]
    semi, axes = _eig2(shape)
    best = _vertex_distance(center, semi, axes, verts[0])
    for v in verts[1:]:
        best = ca.fmin(best, _vertex_distance(center, semi, axes, v))
    root = ca.horzcat(*(s * v for s, v in zip(semi, axes, strict=True)))  # L, L Lᵀ = X
    for i, j in pairs:
        start, along = verts[i], verts[j] - verts[i]
        normal = np.array([along[1], -along[0]]) / np.linalg.norm(along)
        offset = float(normal @ start)
        ltn = ca.mtimes(root.T, ca.DM(normal))
        xn = ca.mtimes(root, ltn)
        sigma = ca.norm_2(ltn)
        gap = ca.dot(ca.DM(normal), center) - offset
        apart = ca.fabs(gap) > sigma
        safe = ca.if_else(sigma > 0, sigma, 1.0)
        coef = ca.if_else(sigma > 0, ca.if_else(apart, ca.sign(gap) / safe, gap / safe**2), 0.0)
        x = center - coef * xn
        y = ca.if_else(apart, x - (ca.dot(ca.DM(normal), x) - offset) * ca.DM(normal), x)
        lam = ca.dot(y - ca.DM(start), ca.DM(along)) / float(along @ along)
        on_edge = ca.logic_and(lam >= 0.0, lam <= 1.0)
        best = ca.fmin(best, ca.if_else(on_edge, ca.fmax(ca.fabs(gap) - sigma, 0.0), ca.inf))
    if wall.closed:
        normals, offsets = wall.normals, wall.offsets
        inside = ca.dot(ca.DM(normals[0]), center) <= float(offsets[0])
        for normal, offset in zip(normals[1:], offsets[1:], strict=True):
            inside = ca.logic_and(inside, ca.dot(ca.DM(normal), center) <= float(offset))
        best = ca.if_else(inside, 0.0, best)
    return best


#: Newton steps of :func:`farthest_squared_distance` (monotone from the left on a
#: concave secular function; the numpy form stops once converged, steps after that
#: are zero, so the fixed count reproduces it).
FARTHEST_STEPS = 60


def measured_position(center: ca.SX, shape: ca.SX, cov: ca.SX, indices: tuple[int, ...],
                      use: str = "set", kappa: float = 0.0) -> tuple[ca.SX, ca.SX]:
    """``formulations.rewards.measured_positions`` of one set, as CasADi expressions."""
    pos_c = select(center, indices)
    k = len(indices)
    pos_x = ca.SX.zeros(k, k) if use == "mean" else select(shape, indices)
    if kappa > 0:
        pos_x = minkowski_trace(pos_x, kappa**2 * select(cov, indices))
    return pos_c, pos_x


def farthest_squared_distance(offset: ca.SX, shape: ca.SX) -> ca.SX:
    """``max_{‖v‖≤1} ‖a + L v‖²`` (``L Lᵀ = P``) for ``k = 1, 2``, as
    ``formulations.navigation_rewards.farthest_squared_distances``.

    With the eigenvalues ``λᵢ`` of ``P`` and ``αᵢ`` the coordinates of ``a`` along
    its axes the value is ``min_{μ ≥ λ_max} μ + Σᵢ αᵢ² μ/(μ − λᵢ)``, the minimiser the
    root of the secular equation ``Σᵢ λᵢ αᵢ²/(μ − λᵢ)² = 1`` (or ``λ_max`` in the hard
    case), found by :data:`FARTHEST_STEPS` Newton steps on ``1 − 1/‖p(μ)‖`` from
    ``μ₀ = maxᵢ (λᵢ + √λᵢ |αᵢ|)``, the closed-form 2 × 2 eigendecomposition.

    Raises
    ------
    NotSymbolic
        For ``k > 2``.
    """
    k = offset.size1()
    if k == 1:
        return (ca.fabs(offset[0]) + ca.sqrt(ca.fmax(shape[0, 0], 0.0))) ** 2
    if k != 2:
        raise NotSymbolic(f"no closed-form farthest point of a {k}-D ellipsoid here "
                          "(1-D and 2-D positions only)")
    a, b, d = shape[0, 0], 0.5 * (shape[0, 1] + shape[1, 0]), shape[1, 1]
    mid, rad = 0.5 * (a + d), ca.sqrt((0.5 * (a - d)) ** 2 + b**2)
    lam = [ca.fmax(mid + rad, 0.0), ca.fmax(mid - rad, 0.0)]
    theta = 0.5 * ca.atan2(2.0 * b, a - d)
    cos, sin = ca.cos(theta), ca.sin(theta)
    alpha = [cos * offset[0] + sin * offset[1], -sin * offset[0] + cos * offset[1]]
    return _secular_max(lam, alpha)


def _secular_max(lam: list[ca.SX], alpha: list[ca.SX]) -> ca.SX:
    """The value of :func:`farthest_squared_distance` from eigenvalues and coordinates."""
    g2 = [li * ai * ai for li, ai in zip(lam, alpha, strict=True)]
    mu = lam[0] + ca.sqrt(g2[0])
    for li, gi in zip(lam[1:], g2[1:], strict=True):
        mu = ca.fmax(mu, li + ca.sqrt(gi))
    for _ in range(FARTHEST_STEPS):
        den = [mu - li for li in lam]
        pos = [ca.logic_and(di > 0, gi > 0) for di, gi in zip(den, g2, strict=True)]
        safe = [ca.if_else(p, di, 1.0) for p, di in zip(pos, den, strict=True)]
        p2 = sum(ca.if_else(p, gi / si**2, 0.0) for p, gi, si in zip(pos, g2, safe,
                                                                     strict=True))
        q2 = sum(ca.if_else(p, gi / si**3, 0.0) for p, gi, si in zip(pos, g2, safe,
                                                                     strict=True))
        ok = ca.logic_and(q2 > 0, p2 > 1.0)
        step = ca.if_else(ok, p2 / ca.if_else(ok, q2, 1.0) * (ca.sqrt(p2) - 1.0), 0.0)
        mu = mu + ca.fmax(step, 0.0)
    value = mu
    for li, ai in zip(lam, alpha, strict=True):
        gap = mu - li
        ratio = ca.if_else(li <= 0, 1.0, ca.if_else(gap > 0, mu / ca.if_else(gap > 0, gap, 1.0),
                                                    0.0))
        value = value + ai * ai * ratio
    return value
