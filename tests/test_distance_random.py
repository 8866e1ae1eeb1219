"""Every exact distance method against an independent oracle on random cases.

The oracle never calls the distance code: it samples the ellipsoid's boundary
``c + L u`` densely (``L`` from :attr:`setnmpc.Ellipsoid.sqrt`, the set's definition), measures each
sample's distance to the wall with the wall's own ``project``, and refines the best
sample with a general-purpose scipy minimiser (bounded Brent over the angle in
2-D; in 3-D BFGS over the boundary with the analytic gradient).
For disjoint sets the closest
point of ``E`` lies on its boundary, so that is the distance; overlap is detected
independently (centre in the wall or a wall vertex in ``E``, or a boundary sample
in the wall). The oracle is a feasible value, so every exact method must be ≤ it
and within tolerance of it.

Cases mix full-rank, rank-1, zero, near-singular (eigenvalue ratio 1e-10) and
ball shapes, and a third of them are moved to touch, nearly touch (gap 1e-6 of
the original distance) or overlap the wall.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize, minimize_scalar

import setnmpc as sn
from formulations import HalfPlane, Line, Polygon, Segment, Walls
from solvers import approximate_distance_batch, exact_distance, exact_distance_batch
from solvers.distance import backend

N_CASES = 1000
#: Agreement with the oracle: 1e-9 absolute + 1e-7 relative (SOCP: interior point).
FAST_ATOL, SOCP_ATOL, RTOL = 1e-9, 5e-8, 1e-7

WALLS_2D = {
    "halfplane": HalfPlane([0.3, 1.0], 0.5),
    "line": Line([1.0, -0.4], 0.2),
    "segment": Segment([-1.0, 0.5], [2.0, -0.5]),
    "point": Segment([0.5, 0.5], [0.5, 0.5]),
    "polygon": Polygon([[0, 0], [2, -0.5], [3, 1], [1.5, 2.5], [-0.5, 1.5]]),
    "union": Walls([Segment([-3, -2], [-3, 2]), Polygon([[1, 1], [2, 1], [1.5, 2]]),
                    HalfPlane([0, 1], -3)]),
}
CUBOID = Polygon.from_inequalities(
    np.vstack([np.eye(3), -np.eye(3), [[1, 1, 1]]]), [1, 0.5, 2, 1, 0.5, 2, 2.5])


def _shapes(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    q, _ = np.linalg.qr(rng.standard_normal((n, k, k)))
    eig = rng.uniform(0.01, 2.0, (n, k)) ** 2
    kind = rng.integers(0, 5, n)
    eig[kind == 1, 1:] = 0.0                       # rank 1
    eig[kind == 2] = 0.0                           # a point
    eig[kind == 3, 0] = np.max(eig[kind == 3], axis=1)
    eig[kind == 3, 1:] = eig[kind == 3, :1] * 1e-10  # near-singular (ratio 1e-10)
    eig[kind == 4] = eig[kind == 4, :1]            # ball
    return np.einsum("bij,bj,bkj->bik", q, eig, q)


def _eig_sqrt(shapes: np.ndarray) -> np.ndarray:
    # The set's definition (semi-axes below the rank cut are zero) from the core.
    return np.stack([sn.Ellipsoid(np.zeros(len(x)), x).sqrt for x in shapes])


def _overlaps(centers, shapes, wall) -> np.ndarray:
    hit = np.asarray(wall.contains(centers, tol=1e-12))
    for member in wall.members:
        verts = getattr(member, "vertices", None)
        if verts is not None:
            for i in np.flatnonzero(~hit):
                hit[i] = bool(np.any(sn.Ellipsoid(centers[i], shapes[i]).contains(verts,
                                                                                  tol=1e-12)))
    return hit


def oracle_2d(centers, shapes, wall, grid=1024):
    """Dense boundary sampling + bounded Brent refinement of the angle."""
    root = _eig_sqrt(shapes)
    theta = np.linspace(0, 2 * np.pi, grid, endpoint=False)
    u = np.column_stack([np.cos(theta), np.sin(theta)])
    pts = centers[:, None, :] + np.einsum("bij,gj->bgi", root, u)
    d = wall.distance_to(pts.reshape(-1, 2)).reshape(len(centers), grid)
    out = d.min(axis=1)
    h = 2 * np.pi / grid
    for i in np.flatnonzero(out > 0):
        t0 = theta[d[i].argmin()]

        # Offset from the grid point, so Brent's relative x-tolerance stays tiny.
        def f(dt, i=i, t0=t0):
            t = t0 + dt
            return float(wall.distance_to(centers[i] + root[i] @ [np.cos(t), np.sin(t)]))

        res = minimize_scalar(f, bounds=(-h, h), method="bounded", options={"xatol": 1e-14})
        out[i] = min(out[i], res.fun)
    out[_overlaps(centers, shapes, wall)] = 0.0
    return out


def oracle_3d(centers, shapes, wall, n_dirs=600, refine=None):
    """Boundary sampling on a Fibonacci sphere + BFGS over the boundary.

    Only the cases in ``refine`` (default: all) get the BFGS step; the rest keep
    the sampled upper bound. ``x(z) = c + L z/‖z‖`` and ``f(z) = ‖x − P_W(x)‖``,
    whose gradient is
    ``(∂x/∂z)ᵀ (x − P_W(x))/f`` (the distance to a convex set is C¹ off the set).
    """
    root = _eig_sqrt(shapes)
    k = np.arange(n_dirs) + 0.5
    polar, azim = np.arccos(1 - 2 * k / n_dirs), np.pi * (1 + 5**0.5) * k
    dirs = np.column_stack([np.cos(azim) * np.sin(polar), np.sin(azim) * np.sin(polar),
                            np.cos(polar)])
    pts = centers[:, None, :] + np.einsum("bij,gj->bgi", root, dirs)
    d = wall.distance_to(pts.reshape(-1, 3)).reshape(len(centers), -1)
    out = d.min(axis=1)
    for i in np.flatnonzero(out > 0) if refine is None else refine:
        def f(z, i=i):
            nz = np.linalg.norm(z)
            u = z / nz
            x = centers[i] + root[i] @ u
            r = x - wall.project(x)
            dist = float(np.linalg.norm(r))
            jac = root[i] @ (np.eye(3) - np.outer(u, u)) / nz
            return dist, jac.T @ r / max(dist, 1e-300)

        res = minimize(f, dirs[d[i].argmin()], jac=True, method="BFGS",
                       options={"gtol": 1e-12, "maxiter": 500})
        out[i] = min(out[i], float(res.fun))
    out[_overlaps(centers, shapes, wall)] = 0.0
    return out


def _cases(wall, seed, n=N_CASES):
    """Random ellipsoids near the wall; a third moved to touch, nearly touch or overlap."""
    rng = np.random.default_rng(seed)
    k = wall.dim
    shapes = _shapes(rng, n, k)
    centers = rng.uniform(-4, 4, (n, k))
    ref = exact_distance_batch(centers, shapes, wall, method="socp")
    move = rng.random(n) < 1 / 3
    # Translating E by t (y − x) along its own closest pair leaves (1 − t) d.
    t = rng.choice([1.0, 1.0 - 1e-6, 1.5], n)
    shift = np.where(move, t, 0.0)[:, None] * (ref.wall_points - ref.ellipsoid_points)
    return centers + shift, shapes


def _check_exact(res, oracle, centers, shapes, wall, atol):
    d = res.distances
    err = np.abs(d - oracle)
    worst = int(np.argmax(err - atol - RTOL * oracle))
    assert np.all(err <= atol + RTOL * oracle), (
        f"case {worst}: {d[worst]!r} vs oracle {oracle[worst]!r} for "
        f"Ellipsoid({centers[worst].tolist()}, {shapes[worst].tolist()}), {wall!r}")
    assert np.all(d <= oracle + atol)
    # The returned pair is feasible and realises the distance.
    assert np.all(np.asarray(wall.contains(res.wall_points, tol=1e-7)))
    gap = np.abs(np.linalg.norm(res.ellipsoid_points - res.wall_points, axis=1) - d)
    assert np.all(gap <= 1e-7 * (1 + d))
    for i in range(0, len(d), 37):
        assert sn.Ellipsoid(centers[i], shapes[i]).contains(res.ellipsoid_points[i], tol=1e-7)


@pytest.fixture(scope="module", params=sorted(WALLS_2D))
def case_2d(request):
    wall = WALLS_2D[request.param]
    centers, shapes = _cases(wall, seed=sorted(WALLS_2D).index(request.param))
    return wall, centers, shapes, oracle_2d(centers, shapes, wall)


@pytest.fixture(scope="module")
def case_3d():
    centers, shapes = _cases(CUBOID, seed=99)
    return CUBOID, centers, shapes, oracle_3d(centers, shapes, CUBOID, n_dirs=200, refine=[])


@pytest.mark.parametrize("method", ["auto", "dual", "socp", "closed_form"])
def test_exact_2d_agrees_with_oracle(case_2d, method):
    wall, centers, shapes, oracle = case_2d
    if method != "auto" and not all(backend(method).accepts(m) for m in wall.members):
        pytest.skip(f"{method} does not accept {type(wall).__name__}")
    res = exact_distance_batch(centers, shapes, wall, method=method)
    assert np.all(res.status == "optimal")
    _check_exact(res, oracle, centers, shapes, wall, SOCP_ATOL if method == "socp" else FAST_ATOL)
    overlap = oracle <= OVERLAP_TOL
    assert np.mean(overlap) > 0.05 and np.mean(~overlap) > 0.15  # both regimes


#: A case counts as overlapping (or touching) when the oracle's distance is at most this.
#: Where the boundary crosses a flat wall the oracle minimises a V-shaped function
#: with Brent's method (angle tolerance 1e-14), which leaves 1e-14 .. 3e-11 instead
#: of an exact zero, depending on the CPU and BLAS; an exact-zero count is a lottery.
OVERLAP_TOL = 1e-9


@pytest.mark.parametrize("name", ["line", "halfplane"])
def test_overlaps_counted_by_the_oracle_match_the_support_function(name):
    """A flat wall ``nᵀx = b`` (``≤ b``) meets ``E(c, M)`` iff ``|nᵀc − b|`` (``nᵀc − b``) is
    at most ``h_E(n) − nᵀc = √(nᵀMn)``, ``n`` a unit normal; cases within 1e-8 of
    touching are left out (either answer is right there)."""
    wall = WALLS_2D[name]
    centers, shapes = _cases(wall, seed=sorted(WALLS_2D).index(name), n=300)
    oracle = oracle_2d(centers, shapes, wall)
    n = np.asarray(wall.normal, dtype=float)
    scale = np.linalg.norm(n)
    offset = (centers @ n - wall.offset) / scale
    reach = np.sqrt(np.maximum(np.einsum("i,bij,j->b", n, shapes, n), 0.0)) / scale
    gap = (np.abs(offset) if name == "line" else offset) - reach
    clear = np.abs(gap) > 1e-8
    assert np.array_equal((oracle <= OVERLAP_TOL)[clear], (gap <= 0)[clear])
    assert np.mean(gap[clear] <= 0) > 0.05


def _dual_lower_bound(centers, shapes, wall, x, y):
    """Weak duality: for unit a, min_W aᵀy − max_E aᵀx ≤ d (support via the core)."""
    a = y - x
    a /= np.maximum(np.linalg.norm(a, axis=1), 1e-300)[:, None]
    support = np.array([sn.Ellipsoid(c, m).support(ai)
                        for c, m, ai in zip(centers, shapes, a, strict=True)])
    return np.maximum(wall.min_dot(a) - support, 0.0)


def test_exact_3d_polytope_is_bracketed(case_3d):
    """All cases: dual lower bound ≤ SOCP ≤ sampled boundary (upper bound)."""
    wall, centers, shapes, upper = case_3d
    res = exact_distance_batch(centers, shapes, wall)
    assert "socp" in res.method and np.all(res.status == "optimal")
    lower = _dual_lower_bound(centers, shapes, wall, res.ellipsoid_points, res.wall_points)
    assert np.all(res.distances <= upper + SOCP_ATOL)
    # The bound uses the SOCP's own direction, so it is only as sharp as that direction.
    assert np.all(res.distances - lower <= 1e-5 * (1 + res.distances))
    assert np.all(np.asarray(wall.contains(res.wall_points, tol=1e-7)))


def test_exact_3d_polytope_agrees_with_bfgs_oracle(case_3d):
    """A BFGS-refined oracle on 150 cases away from touching (it is slow in 3-D)."""
    wall, centers, shapes, _ = case_3d
    res = exact_distance_batch(centers, shapes, wall)
    idx = np.flatnonzero(res.distances > 1e-3)[:150]
    oracle = oracle_3d(centers[idx], shapes[idx], wall)
    d = res.distances[idx]
    # The oracle is an upper bound; BFGS sometimes stalls at polytope edges (a few
    # cases, up to ~1e-5 above), so the one-sided check is strict and the agreement
    # is asserted on the bulk (median error ~3e-11).
    assert np.all(d <= oracle + SOCP_ATOL)
    assert np.quantile(oracle - d, 0.9) <= SOCP_ATOL
    assert np.median(np.abs(oracle - d)) <= 1e-9


def test_3d_halfspace_closed_form_matches_socp():
    rng = np.random.default_rng(5)
    wall = HalfPlane([1.0, -2.0, 0.5], 0.3)
    centers, shapes = rng.uniform(-3, 3, (N_CASES, 3)), _shapes(rng, N_CASES, 3)
    fast = exact_distance_batch(centers, shapes, wall)
    ref = exact_distance_batch(centers, shapes, wall, method="socp")
    assert fast.method == "closed_form"
    assert np.allclose(fast.distances, ref.distances, rtol=RTOL, atol=SOCP_ATOL)


def _check_brackets(centers, shapes, wall, atol):
    exact = exact_distance_batch(centers, shapes, wall).distances
    ball = approximate_distance_batch(centers, shapes, wall, "ball").distances
    sampled = approximate_distance_batch(centers, shapes, wall, "sampled").distances
    center = approximate_distance_batch(centers, shapes, wall, "center").distances
    assert np.all(ball <= exact + atol)
    assert np.all(exact <= sampled + atol)
    assert np.all(exact <= center + atol)


def test_ball_below_exact_below_sampled_2d(case_2d):
    wall, centers, shapes, _ = case_2d
    _check_brackets(centers, shapes, wall, FAST_ATOL)


def test_ball_below_exact_below_sampled_3d(case_3d):
    wall, centers, shapes, _ = case_3d
    _check_brackets(centers, shapes, wall, SOCP_ATOL)


@settings(derandomize=True, deadline=None, max_examples=40)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(0, 2), st.floats(0, 2),
       st.floats(0, np.pi))
def test_single_call_equals_batch_item(cx, cy, a, b, angle):
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    ell = sn.Ellipsoid([cx, cy], rot @ np.diag([a * a, b * b]) @ rot.T)
    wall = WALLS_2D["polygon"]
    batch = exact_distance_batch(ell.center[None], ell.shape[None], wall)
    # The single call uses the Ellipsoid's own square root; same set, same value.
    assert exact_distance(ell, wall) == pytest.approx(batch.distances[0], abs=1e-12)
    assert exact_distance(ell, wall, "dual") == pytest.approx(batch.distances[0], abs=1e-12)
