"""Euclidean distance from points to an ellipsotope, with a certified lower bound.

``dist(x, M) = min ‖c + G ξ + Σ_j L_j v_j − x‖`` over ``‖ξ‖_∞ ≤ 1``, ``‖v_j‖ ≤ 1`` is
solved by accelerated projected gradient (FISTA, step ``1/‖[G, L_1, …]‖₂²``) with the
gradient restart of O'Donoghue and Candès (momentum reset where it points uphill,
which makes the convergence linear here: the objective is strongly convex in the
image ``y = c + G ξ + …``). Every iterate ``y ∈ M`` gives the upper bound
``‖x − y‖``, and its direction ``a = (x − y)/‖x − y‖`` the lower bound
``aᵀx − h(a)`` (weak duality: ``aᵀy' ≤ h(a)`` for every ``y' ∈ M``). Points are
iterated in rounds until ``upper − lower ≤ gap · scale`` (``scale = ‖G‖₁ + Σ‖L_j‖_F``)
or, for a containment test, until each is decided (``upper ≤ tol`` or ``lower > tol``).

Measured on random 3-D sets (two generators, terms of ranks 2 and 3), points 10⁻⁶ ·
scale outside along random normals: 500 plain iterations (the former method) leave
the bounds 0.21 · scale apart and accept 67 % of them; with restart, 8,000 iterations
leave 8e-9 · scale and accept none.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: Most iterations per point (the rounds stop earlier once the bounds are tight).
MAX_ITERATIONS = 40_000

#: Iterations per round between checks of the bounds.
ROUND = 250

#: Relative gap ``(upper − lower) / scale`` at which :func:`distance_bounds` stops.
GAP = 1e-10


def project_blocks(z: np.ndarray, sizes: list[int]) -> np.ndarray:
    """Project each row: the first block onto the box ``[−1, 1]``, the others onto balls."""
    out = np.empty_like(z)
    start = 0
    for j, size in enumerate(sizes):
        part = z[:, start:start + size]
        if j == 0:
            out[:, start:start + size] = np.clip(part, -1.0, 1.0)
        else:
            norm = np.linalg.norm(part, axis=1, keepdims=True)
            out[:, start:start + size] = part / np.maximum(norm, 1.0)
        start += size
    return out


def distance_bounds(center: np.ndarray, blocks: list[np.ndarray],
                    support: Callable[[np.ndarray], np.ndarray], x: np.ndarray,
                    iterations: int, decide: tuple[float, float] | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """``(upper, lower)`` of the distance of each row of ``x`` (module notes).

    Parameters
    ----------
    center : numpy.ndarray, shape (n,)
        ``c``.
    blocks : list of numpy.ndarray
        ``[G, L_1, …]`` (``G`` first, possibly with no columns).
    support : callable
        ``h`` of the set for ``(k, n)`` unit rows.
    x : numpy.ndarray, shape (k, n)
        The points.
    iterations : int
        The most iterations per point.
    decide : (float, float), optional
        ``(reject, accept)``: stop a point once ``lower > reject`` or
        ``upper ≤ accept`` (containment); default: once ``upper − lower ≤ GAP · scale``.

    Returns
    -------
    upper, lower : numpy.ndarray, shape (k,)
        ``lower ≤ dist ≤ upper``, ``lower ≥ 0``.
    """
    mat = np.hstack(blocks)
    sizes = [b.shape[1] for b in blocks]
    scale = float(np.abs(blocks[0]).sum() + sum(np.linalg.norm(b) for b in blocks[1:]))
    lip = max(float(np.linalg.norm(mat, 2)) ** 2, 1e-300)
    k = x.shape[0]
    target = x - center
    z = np.zeros((k, mat.shape[1]))
    yk, t = z.copy(), np.ones(k)
    upper, lower = np.full(k, np.inf), np.zeros(k)
    live = np.arange(k)
    done = 0
    while live.size and done < iterations:
        steps = min(ROUND, iterations - done)
        zl, yl, tl, tg = z[live], yk[live], t[live], target[live]
        for _ in range(steps):
            z_new = project_blocks(yl - ((yl @ mat.T - tg) @ mat) / lip, sizes)
            tl = np.where(np.einsum("kr,kr->k", yl - z_new, z_new - zl) > 0.0, 1.0, tl)
            t_new = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * tl * tl))
            yl = z_new + ((tl - 1.0) / t_new)[:, None] * (z_new - zl)
            zl, tl = z_new, t_new
        done += steps
        z[live], yk[live], t[live] = zl, yl, tl
        resid = tg - zl @ mat.T
        up = np.linalg.norm(resid, axis=1)
        safe = np.where(up > 0.0, up, 1.0)
        a = resid / safe[:, None]
        lo = np.where(up > 0.0, np.einsum("kn,kn->k", a, x[live]) - support(a), 0.0)
        upper[live] = np.minimum(upper[live], up)
        lower[live] = np.maximum(lower[live], lo)
        if decide is None:
            settled = upper[live] - lower[live] <= GAP * scale
        else:
            settled = (lower[live] > decide[0]) | (upper[live] <= decide[1])
        live = live[~settled]
    return upper, np.maximum(lower, 0.0)
