"""Ellipsotope containment and distance in 3-D and more (issue 30, item 4).

Oracles: a point ``s(n) + ε n`` (``s(n)`` the support point along the unit ``n``)
is outside by exactly ``ε`` (``n`` is an outward normal there), which the support
function confirms (``nᵀx > h(n)``); the distance against the SOCP
``min ‖c + Gξ + Σ L_j v_j − x‖`` solved by cvxpy (Clarabel).
"""

from __future__ import annotations

import numpy as np
import pytest

from setnmpc import Ellipsotope


def _random_set(rng: np.random.Generator, dim: int) -> tuple[Ellipsotope, float]:
    gens = rng.normal(size=(dim, 2))
    terms = [rng.normal(size=(dim, 2)), 0.5 * rng.normal(size=(dim, dim))]
    scale = float(np.abs(gens).sum() + sum(np.linalg.norm(t) for t in terms))
    return Ellipsotope(rng.normal(size=dim), gens, terms), scale


@pytest.mark.parametrize("dim", [3, 4])
def test_points_just_outside_are_rejected_and_just_inside_accepted(dim: int) -> None:
    rng = np.random.default_rng(dim)
    rejected = total = 0
    for _ in range(6):
        ms, scale = _random_set(rng, dim)
        dirs = rng.normal(size=(40, dim))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        tips = ms._support_points(dirs)
        outside = tips + 1e-6 * scale * dirs
        # the support function confirms every one is outside
        assert np.all(np.einsum("kn,kn->k", dirs, outside) > ms.support(dirs))
        rejected += int(np.sum(~ms.contains(outside, tol=1e-9)))
        total += len(outside)
        inside = ms.center + (1.0 - 1e-6) * (tips - ms.center)
        assert np.all(ms.contains(inside, tol=1e-9))
    assert rejected == total


def test_distance_bounds_against_the_socp() -> None:
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(7)
    for _ in range(4):
        ms, scale = _random_set(rng, 3)
        pts = ms.center + scale * rng.normal(size=(5, 3))
        upper, lower = ms.distance_to(pts)
        for x, up, lo in zip(pts, upper, lower, strict=True):
            xi = cp.Variable(ms.generators.shape[1])
            vs = [cp.Variable(t.shape[1]) for t in ms.terms]
            point = ms.center + ms.generators @ xi + sum(t @ v for t, v in
                                                          zip(ms.terms, vs, strict=True))
            cons = [cp.abs(xi) <= 1] + [cp.norm(v) <= 1 for v in vs]
            prob = cp.Problem(cp.Minimize(cp.norm(point - x)), cons)
            prob.solve(solver=cp.CLARABEL)
            ref = float(prob.value)
            assert lo <= ref + 1e-7 * scale
            assert up >= ref - 1e-7 * scale
            assert up - lo <= 1e-8 * scale     # formerly 7.6e-4 · scale apart
