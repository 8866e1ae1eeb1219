"""Structured mean sets: exact Minkowski sums of a zonotope and ellipsoids.

An (unconstrained) *ellipsotope* (Kousik, Dai and Gao [1]_) is

    M = { c + G ξ + Σ_j L_j v_j : ‖ξ‖_∞ ≤ 1, ‖v_j‖₂ ≤ 1 },

the exact Minkowski sum of the zonotope ``c + G ξ`` (its columns are *generators*,
one per constant unknown error such as a landmark offset) and the ellipsoids
``E(0, L_j L_jᵀ)`` (*terms*: the per-step bias of a prediction, a folded history,
a disc-shaped constant error). The paper's ellipsoid ``E(c, X)`` is the case of one
term ``L Lᵀ = X`` and no generators. Every linear operation is exact on this form:

- affine map: ``A M + b = { (A c + b) + (A G) ξ + Σ_j (A L_j) v_j }``;
- Minkowski sum: append the generators and terms;
- support: ``h(n) = nᵀ c + ‖Gᵀ n‖₁ + Σ_j ‖L_jᵀ n‖``, attained at
  ``c + G sign(Gᵀ n) + Σ_j L_j L_jᵀ n / ‖L_jᵀ n‖``;
- projection onto coordinates: the rows of ``c``, ``G`` and every ``L_j``.

Only :meth:`Ellipsotope.fold` (and :meth:`Ellipsotope.bounding_ellipsoid`)
approximate: they replace terms by an outer ellipsoid with the trace-optimal
multi-term sum ``(Σ_j √tr X_j) (Σ_j X_j / √tr X_j)``.

References
----------
.. [1] S. Kousik, A. Dai and G. X. Gao, "Ellipsotopes: uniting ellipsoids and
   zonotopes for reachability analysis and fault detection", IEEE Transactions on
   Automatic Control, 2022 (arXiv:2108.01750).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .ellipsoid import Ellipsoid
from .ellipsotope_distance import MAX_ITERATIONS, distance_bounds
from .errors import DimensionError, InvalidInputError, InvalidTypeError
from .folding import FOLD_METHODS, fold_adjacent, fold_smallest
from .validation import (
    as_choice,
    as_float_array,
    as_indices,
    as_int,
    as_real,
    as_rng,
    as_vector,
)

#: Directions of the containment test of sets of dimension 2.
CONTAIN_DIRECTIONS = 1024

#: Most iterations of the projected-gradient distance of :meth:`Ellipsotope.distance_to`.
DISTANCE_ITERATIONS = MAX_ITERATIONS

#: Most iterations of :meth:`Ellipsotope.contains` in 3-D and more (undecided: accepted).
CONTAIN_ITERATIONS = 20_000

#: Relative distance within which :meth:`Ellipsotope.contains` accepts (module notes).
CONTAIN_RTOL = 1e-7


def outer_sum_shape(shapes: Sequence[np.ndarray], weights: np.ndarray | None = None
                    ) -> np.ndarray:
    """Outer ellipsoid of the Minkowski sum of ``E(0, X_j)``: ``(Σ p_j) (Σ X_j / p_j)``.

    Parameters
    ----------
    shapes : sequence of numpy.ndarray, each (n, n)
        The PSD shapes ``X_j``.
    weights : numpy.ndarray, shape (len(shapes),), optional
        ``p_j > 0``; default ``√tr X_j`` (the trace-optimal choice). Zero shapes
        are skipped (an exact sum).

    Returns
    -------
    numpy.ndarray, shape (n, n)
        ``(Σ_j p_j) Σ_j X_j / p_j`` over the nonzero ``X_j``: for every ``p_j > 0`` it
        contains the sum (Cauchy–Schwarz on the support ``Σ_j √(aᵀX_j a)``).
    """
    n = shapes[0].shape[0] if shapes else 0
    p = (np.array([np.sqrt(max(np.trace(s), 0.0)) for s in shapes]) if weights is None
         else np.asarray(weights, dtype=float))
    out = np.zeros((n, n))
    keep = [j for j, s in enumerate(shapes) if np.trace(s) > 0.0 and p[j] > 0.0]
    if not keep:
        return out
    total = float(sum(p[j] for j in keep))
    for j in keep:
        out += shapes[j] / p[j]
    out *= total
    return 0.5 * (out + out.T)


class Ellipsotope:
    """The set ``M = { c + G ξ + Σ_j L_j v_j : ‖ξ‖_∞ ≤ 1, ‖v_j‖ ≤ 1 }``.

    Parameters
    ----------
    center : array_like, shape (n,)
        The centre ``c``.
    generators : array_like, shape (n, k), optional
        ``G``: one column per constant bounded error ``ξ_i ∈ [−1, 1]`` (default none).
    terms : sequence of array_like, each shape (n, r_j), optional
        The roots ``L_j`` of the ellipsoidal terms ``E(0, L_j L_jᵀ)`` (default none).

    Raises
    ------
    TypeError
        If an argument is not an array of numbers or ``terms`` is not a sequence.
    ValueError
        If a matrix does not have ``n`` rows, is not 2-D or holds NaN/inf.

    Notes
    -----
    :meth:`from_ellipsoid` gives the paper's ``E(c, X)`` as the case of one term.
    """

    __slots__ = ("_center", "_generators", "_stack", "_terms")

    def __init__(self, center: object, generators: object = None,
                 terms: Sequence[object] = ()) -> None:
        c = as_vector(center, "center")
        n = c.size
        g = np.zeros((n, 0)) if generators is None else _columns(generators, "generators", n)
        if isinstance(terms, (str, bytes)) or not isinstance(terms, Sequence):
            raise InvalidTypeError("terms must be a sequence of (n, r) matrices, got "
                                   f"{type(terms).__name__}", argument="terms")
        roots = tuple(_columns(t, f"terms[{j}]", n) for j, t in enumerate(terms))
        self._set(c, g, roots)

    def _set(self, c: np.ndarray, g: np.ndarray, roots: tuple[np.ndarray, ...]) -> None:
        for arr in (c, g, *roots):
            arr.setflags(write=False)
        self._center, self._generators, self._terms = c, g, roots
        self._stack: tuple[np.ndarray, np.ndarray] | None = None

    @classmethod
    def _new(cls, center: np.ndarray, generators: np.ndarray,
                 terms: Sequence[np.ndarray]) -> Ellipsotope:
        """A set from arrays the library computed (finite, matching sizes): no checks."""
        out = cls.__new__(cls)
        out._set(np.asarray(center, dtype=float), np.asarray(generators, dtype=float),
                 tuple(np.asarray(t, dtype=float) for t in terms))
        return out

    @classmethod
    def from_ellipsoid(cls, ellipsoid: Ellipsoid) -> Ellipsotope:
        """The ellipsoid ``E(c, X)`` as the ellipsotope with the one term ``L = √X``.

        Parameters
        ----------
        ellipsoid : Ellipsoid
            ``E(c, X)``.

        Returns
        -------
        Ellipsotope
            ``{c + L v : ‖v‖ ≤ 1}`` with ``L Lᵀ = X`` (no term when ``X = 0``).

        Raises
        ------
        InvalidTypeError
            When ``ellipsoid`` is not an :class:`~setnmpc.Ellipsoid`.
        """
        if not isinstance(ellipsoid, Ellipsoid):
            raise InvalidTypeError("ellipsoid must be an Ellipsoid, got "
                                   f"{type(ellipsoid).__name__}", argument="ellipsoid")
        root = ellipsoid.sqrt
        terms = (root,) if root.shape[1] and np.any(root) else ()
        return cls._new(ellipsoid.center, np.zeros((ellipsoid.dim, 0)), terms)

    @property
    def center(self) -> np.ndarray:
        """The centre ``c`` (read-only)."""
        return self._center

    @property
    def generators(self) -> np.ndarray:
        """``G``, shape ``(n, k)`` (read-only)."""
        return self._generators

    @property
    def terms(self) -> tuple[np.ndarray, ...]:
        """The roots ``L_j`` of the ellipsoidal terms (read-only arrays)."""
        return self._terms

    @property
    def dim(self) -> int:
        """The dimension ``n``."""
        return int(self._center.size)

    @property
    def spread(self) -> np.ndarray:
        """``G Gᵀ + Σ_j L_j L_jᵀ``: the second-moment size the combined gain weighs."""
        out = self._generators @ self._generators.T
        for t in self._terms:
            out = out + t @ t.T
        return 0.5 * (out + out.T)

    @property
    def shape(self) -> np.ndarray:
        """The shape of :meth:`bounding_ellipsoid` (what ellipsoid-only code reads)."""
        return self._bounding_shape()

    def __repr__(self) -> str:
        return (f"Ellipsotope(dim={self.dim}, generators={self._generators.shape[1]}, "
                f"terms={[t.shape[1] for t in self._terms]})")

    # --- exact operations -------------------------------------------------------------

    def affine(self, A: object, b: object | None = None) -> Ellipsotope:
        """The exact image ``A M + b``.

        Parameters
        ----------
        A : array_like, shape (q, n)
            The linear map.
        b : array_like, shape (q,), optional
            The offset (default zero).

        Returns
        -------
        Ellipsotope
            ``{(A c + b) + (A G) ξ + Σ_j (A L_j) v_j}``.

        Raises
        ------
        DimensionError
            When ``A`` does not have ``n`` columns or ``b`` does not match its rows.
        """
        a = _columns(A, "A", None)
        if a.shape[1] != self.dim:
            raise DimensionError(f"A must have {self.dim} columns, got shape {a.shape}",
                                 argument="A")
        off = np.zeros(a.shape[0]) if b is None else as_vector(b, "b", a.shape[0])
        return Ellipsotope._new(a @ self._center + off, a @ self._generators,
                                    [a @ t for t in self._terms])

    def plus(self, other: Ellipsotope | Ellipsoid) -> Ellipsotope:
        """The exact Minkowski sum ``M ⊕ other`` (generators and terms appended).

        Parameters
        ----------
        other : Ellipsotope or Ellipsoid
            The second summand, of the same dimension.

        Returns
        -------
        Ellipsotope
            ``c + c'``, ``[G, G']`` and the terms of both.

        Raises
        ------
        InvalidTypeError
            When ``other`` is neither an ellipsotope nor an ellipsoid.
        DimensionError
            When the dimensions differ.
        """
        o = other if isinstance(other, Ellipsotope) else None
        if isinstance(other, Ellipsoid):
            o = Ellipsotope.from_ellipsoid(other)
        if o is None:
            raise InvalidTypeError("other must be an Ellipsotope or an Ellipsoid, got "
                                   f"{type(other).__name__}", argument="other")
        if o.dim != self.dim:
            raise DimensionError(f"other must have dimension {self.dim}, got {o.dim}",
                                 argument="other")
        return Ellipsotope._new(self._center + o._center,
                                    np.hstack([self._generators, o._generators]),
                                    [*self._terms, *o._terms])

    def project(self, indices: object) -> Ellipsotope:
        """The exact projection onto the coordinates ``indices``.

        Parameters
        ----------
        indices : sequence of int
            Coordinates to keep, in order.

        Returns
        -------
        Ellipsotope
            The rows ``indices`` of ``c``, ``G`` and every ``L_j``.
        """
        idx = list(as_indices(list(indices) if isinstance(indices, range) else indices,
                              "indices", self.dim))
        return self._project(np.asarray(idx))

    def _project(self, idx: np.ndarray) -> Ellipsotope:
        """:meth:`project` onto checked row indices."""
        return Ellipsotope._new(self._center[idx], self._generators[idx],
                                    [t[idx] for t in self._terms])

    def support(self, direction: ArrayLike) -> np.ndarray | float:
        """The support function ``h(n) = nᵀc + ‖Gᵀn‖₁ + Σ_j ‖L_jᵀn‖`` (exact).

        Parameters
        ----------
        direction : array_like, shape (n,) or (k, n)
            One direction or one per row (need not be unit vectors).

        Returns
        -------
        float or numpy.ndarray, shape (k,)
            ``max_{x ∈ M} nᵀx`` for each direction.

        Raises
        ------
        DimensionError
            When a direction does not have ``n`` components.
        """
        d = as_float_array(direction, "direction")
        single = d.ndim == 1
        rows = d.reshape(1, -1) if single else d
        if rows.ndim != 2 or rows.shape[1] != self.dim:
            raise DimensionError(f"direction must have {self.dim} entries per row, got shape "
                                 f"{np.shape(direction)}", argument="direction")
        out = self._support_rows(rows)
        return float(out[0]) if single else out

    def _stacked(self) -> tuple[np.ndarray, np.ndarray]:
        """The term roots padded to one rank, ``(n, m, r)``, and a mask of real columns."""
        cached = self._stack
        if cached is None:
            rank = max((t.shape[1] for t in self._terms), default=0)
            pad = np.zeros((self.dim, len(self._terms), rank))
            for j, t in enumerate(self._terms):
                pad[:, j, :t.shape[1]] = t
            cached = (pad, np.array([t.shape[1] for t in self._terms]))
            self._stack = cached
        return cached

    def _support_rows(self, rows: np.ndarray) -> np.ndarray:
        """:meth:`support` of checked ``(k, n)`` rows: ``nᵀc + ‖Gᵀn‖₁ + Σ_j ‖L_jᵀn‖``."""
        out = rows @ self._center + np.abs(rows @ self._generators).sum(axis=1)
        pad, _ = self._stacked()
        if pad.shape[1]:
            proj = np.tensordot(rows, pad, axes=(1, 0))          # (k, m, r)
            out = out + np.sqrt(np.einsum("kmr,kmr->km", proj, proj)).sum(axis=1)
        return out

    def half_widths(self) -> np.ndarray:
        """``h(e_i)`` minus ``c_i`` for every coordinate: ``‖G_i‖₁ + Σ_j ‖L_j[i]‖``.

        Returns
        -------
        numpy.ndarray, shape (n,)
            The exact half-width of ``M`` along each coordinate axis.
        """
        out = np.abs(self._generators).sum(axis=1)
        for t in self._terms:
            out = out + np.sqrt(np.sum(t * t, axis=1))
        return out

    def support_point(self, direction: ArrayLike) -> np.ndarray:
        """A point of ``M`` where ``nᵀx`` is largest.

        Parameters
        ----------
        direction : array_like, shape (n,)
            The direction ``n``.

        Returns
        -------
        numpy.ndarray, shape (n,)
            ``c + G sign(Gᵀn) + Σ_j L_j L_jᵀn / ‖L_jᵀn‖`` (terms orthogonal to ``n``
            contribute nothing).
        """
        nvec = as_vector(direction, "direction", self.dim)
        return self._support_points(nvec[None])[0]

    def _support_points(self, rows: np.ndarray) -> np.ndarray:
        pts = self._center + np.sign(rows @ self._generators) @ self._generators.T
        for t in self._terms:
            proj = rows @ t
            norm = np.linalg.norm(proj, axis=1, keepdims=True)
            safe = np.where(norm > 0.0, norm, 1.0)
            pts = pts + (proj / safe) @ t.T
        return pts

    # --- approximations ---------------------------------------------------------------

    def _blocks(self) -> list[np.ndarray]:
        """The summands as roots: one column per generator (a segment), then the terms."""
        return [*(self._generators[:, [i]] for i in range(self._generators.shape[1])),
                *self._terms]

    def bounding_ellipsoid(self, direction: ArrayLike | None = None) -> Ellipsoid:
        """An ellipsoid that contains ``M`` (each generator counted as a segment).

        Parameters
        ----------
        direction : array_like, shape (n,), optional
            With a direction ``ℓ`` the weights are ``p_j = √(ℓᵀ X_j ℓ)`` (floored at
            ``1e-9 √tr X_j``), which makes the ellipsoid's support along ``ℓ`` equal
            to ``h(ℓ)`` of ``M`` (tight); default the trace-optimal ``p_j = √tr X_j``.

        Returns
        -------
        Ellipsoid
            ``E(c, (Σ_j p_j) Σ_j X_j / p_j)`` over the segments ``g gᵀ`` and the terms
            ``X_j = L_j L_jᵀ`` (Cauchy–Schwarz on the support ``Σ_j √(aᵀX_j a)``).
        """
        ell = None if direction is None else as_vector(direction, "direction", self.dim)
        return Ellipsoid._new(self._center, self._bounding_shape(ell))

    def _bounding_shape(self, ell: np.ndarray | None = None, mix: float = 0.0) -> np.ndarray:
        """:meth:`bounding_ellipsoid`'s shape: ``(Σ p_j) M Mᵀ`` with ``M = [L_j / √p_j]``.

        With ``ell``, ``p_j = ‖ℓᵀ L_j‖ + μ ‖L_j‖_F`` for ``mix = μ > 0`` (between the
        direction-tight and the trace-optimal weights), ``max(‖ℓᵀL_j‖, 1e-9 ‖L_j‖_F)``
        for ``μ = 0``.
        """
        blocks = self._blocks()
        if not blocks:
            return np.zeros((self.dim, self.dim))
        p = np.array([np.sqrt(np.sum(b * b)) for b in blocks])
        if ell is not None:
            along = np.array([np.sqrt(np.sum((ell @ b) ** 2)) for b in blocks])
            p = along + mix * p if mix > 0 else np.maximum(along, 1e-9 * p)
        return self._weighted_bound(blocks, p)

    def _weighted_bound(self, blocks: list[np.ndarray], p: np.ndarray) -> np.ndarray:
        """``(Σ p_j) Σ_j L_j L_jᵀ / p_j`` over the blocks with ``p_j > 0`` (zero if none)."""
        keep = p > 0.0
        if not np.any(keep):
            return np.zeros((self.dim, self.dim))
        mat = np.hstack([b / np.sqrt(w) for b, w, k in zip(blocks, p, keep, strict=True) if k])
        out = float(np.sum(p[keep])) * (mat @ mat.T)
        return 0.5 * (out + out.T)

    def _bounding_shape_along(self, directions: np.ndarray, mix: float) -> np.ndarray:
        """A bounding shape tight along several directions at once.

        With ``a_ij = ‖ℓ_iᵀ L_j‖`` and the exact supports ``h_i = Σ_j a_ij`` (rows of
        ``directions`` with ``h_i = 0`` are skipped), the weights

            p_j = (a_1j + μ ‖L_j‖_F) / h_1 + Σ_{i ≥ 2} a_ij / h_i

        give the bound ``(Σ p_j) Σ_j L_j L_jᵀ / p_j``, whose support along every ``ℓ_i``
        is at most ``√(Σ_j p_j) · h_i`` (each ``a_ij² / p_j ≤ a_ij h_i``): the first
        direction weighted as :meth:`_bounding_shape` with ``mix``, every further one
        within a factor ``√(Σ p_j)`` of exact.
        """
        blocks = self._blocks()
        if not blocks:
            return np.zeros((self.dim, self.dim))
        fro = np.array([np.sqrt(np.sum(b * b)) for b in blocks])
        along = np.array([[np.sqrt(np.sum((ell @ b) ** 2)) for b in blocks]
                          for ell in np.atleast_2d(directions)])
        h = along.sum(axis=1)
        p = np.zeros(len(blocks))
        for i, (a, hi) in enumerate(zip(along, h, strict=True)):
            if hi > 0.0:
                p += (a + mix * fro) / hi if i == 0 else a / hi
        p = np.where(p > 0.0, p, 1e-9 * fro / max(float(fro.sum()), 1e-300))
        return self._weighted_bound(blocks, p)

    def fold(self, window: int, keep: int = 0, weigh: np.ndarray | None = None,
             method: str = "smallest") -> Ellipsotope:
        """Keep at most ``window`` terms: fold some into outer ellipsoids.

        Parameters
        ----------
        window : int
            The most terms kept exactly, ``>= 1``.
        keep : int, optional
            The first ``keep`` terms are never folded (persistent errors, e.g. a
            disc-shaped constant offset); default 0.
        weigh : numpy.ndarray, shape (m, n), optional
            Rank the terms and weigh the outer sum by ``‖W L_j‖_F`` (a term with
            ``W L_j = 0`` weighs ``1e-12 ‖L_j‖_F``) instead of ``‖L_j‖_F``: the sum is
            sound for any positive weights, and with ``W`` the rows that matter
            (e.g. a projection) the fold is tight where it is read; default the
            identity.
        method : {"smallest", "adjacent"}
            Which terms are folded (``setnmpc.folding``): the smallest into one
            (default), or neighbouring ones in arrival order.

        Returns
        -------
        Ellipsotope
            The same set when it has at most ``window + keep`` terms; otherwise a
            superset with ``window`` foldable terms (each fold the trace-optimal
            outer sum of the terms it replaces). Generators are never folded.
        """
        window = as_int(window, "window", minimum=1)
        keep = as_int(keep, "keep", minimum=0, maximum=len(self._terms))
        method = as_choice(method, "method", FOLD_METHODS)
        foldable = list(self._terms[keep:])
        if len(foldable) <= window:
            return self
        norms = np.array([np.sqrt(np.sum(t * t)) for t in foldable])
        if weigh is not None:
            part = np.array([np.linalg.norm(weigh @ t) for t in foldable])
            norms = np.where(part > 0.0, part, 1e-12 * norms)
        kept = (fold_smallest(foldable, window, norms, self.dim) if method == "smallest"
                else fold_adjacent(foldable, window, norms, self.dim, weigh))
        return Ellipsotope._new(self._center, self._generators, [*self._terms[:keep], *kept])

    # --- points -----------------------------------------------------------------------

    def sample(self, n: int, rng: object = None) -> np.ndarray:
        """``n`` points of ``M``: ``ξ`` uniform in the box, each ``v_j`` uniform in its ball.

        Parameters
        ----------
        n : int
            Number of points, ``>= 0``.
        rng : numpy.random.Generator, int or None, optional
            The generator or a seed.

        Returns
        -------
        numpy.ndarray, shape (n, dim)
            Members of ``M`` (not uniformly distributed over ``M``).
        """
        n = as_int(n, "n", minimum=0)
        gen = as_rng(rng)
        pts = (self._center
               + gen.uniform(-1.0, 1.0, (n, self._generators.shape[1])) @ self._generators.T)
        for t in self._terms:
            r = t.shape[1]
            v = gen.standard_normal((n, r))
            v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)
            v *= gen.uniform(0.0, 1.0, (n, 1)) ** (1.0 / r)
            pts = pts + v @ t.T
        return pts

    def vertices(self, n: int, rng: object = None) -> np.ndarray:
        """``n`` extreme points: ``ξ ∈ {−1, 1}^k`` and every ``v_j`` on its sphere.

        Parameters
        ----------
        n : int
            Number of points, ``>= 0``.
        rng : numpy.random.Generator, int or None, optional
            The generator or a seed.

        Returns
        -------
        numpy.ndarray, shape (n, dim)
            Random points of ``M`` from its corner combinations (the points a
            worst case is made of).
        """
        n = as_int(n, "n", minimum=0)
        gen = as_rng(rng)
        signs = gen.choice([-1.0, 1.0], (n, self._generators.shape[1]))
        pts = self._center + signs @ self._generators.T
        for t in self._terms:
            v = gen.standard_normal((n, t.shape[1]))
            v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)
            pts = pts + v @ t.T
        return pts

    def boundary(self, num: int = 200) -> np.ndarray:
        """The exact boundary of a 2-D ellipsotope, traced by its support points.

        Parameters
        ----------
        num : int
            Number of directions ``n(θ) = (cos θ, sin θ)`` over ``[0, 2π)``, ``>= 3``.

        Returns
        -------
        numpy.ndarray, shape (num + 1, 2)
            The support points in angular order, closed (last = first): every point
            lies on the boundary of ``M`` and, as ``num`` grows, they trace it.

        Raises
        ------
        DimensionError
            When the ellipsotope is not 2-D (project it first).
        """
        if self.dim != 2:
            raise DimensionError(f"boundary needs a 2-D set, got dimension {self.dim}; "
                                 "project() it first", argument="self")
        num = as_int(num, "num", minimum=3)
        theta = np.linspace(0.0, 2.0 * np.pi, num, endpoint=False)
        pts = self._support_points(np.column_stack([np.cos(theta), np.sin(theta)]))
        return np.vstack([pts, pts[:1]])

    def distance_to(self, points: ArrayLike, iterations: int = DISTANCE_ITERATIONS
                    ) -> tuple[np.ndarray, np.ndarray]:
        """Euclidean distance from points to ``M``, with a certified lower bound.

        Minimizes ``‖c + G ξ + Σ_j L_j v_j − x‖`` over the box and balls by
        accelerated projected gradient with restart
        (``setnmpc.ellipsotope_distance.distance_bounds``); the separating
        direction ``a = (x − y)/‖x − y‖`` of the iterate ``y`` gives the lower bound
        ``aᵀx − h(a)`` (weak duality), so ``lower ≤ dist ≤ upper``; a point stops once
        the two are ``1e-10 · scale`` apart.

        Parameters
        ----------
        points : array_like, shape (k, n) or (n,)
            The points.
        iterations : int
            The most iterations per point (default ``DISTANCE_ITERATIONS``).

        Returns
        -------
        upper, lower : numpy.ndarray, shape (k,)
            ``‖x − y‖`` at the best iterate ``y ∈ M`` and the dual bound (``≥ 0``).

        Raises
        ------
        DimensionError
            When ``points`` does not have ``n`` columns.
        """
        x = self._points(points)
        iterations = as_int(iterations, "iterations", minimum=1)
        return self._distance(x, iterations, None)

    def _points(self, points: ArrayLike) -> np.ndarray:
        x = np.atleast_2d(as_float_array(points, "points"))
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise DimensionError(f"points must have {self.dim} columns, got shape "
                                 f"{np.shape(points)}", argument="points")
        return x

    def _distance(self, x: np.ndarray, iterations: int,
                  decide: tuple[float, float] | None) -> tuple[np.ndarray, np.ndarray]:
        blocks = [self._generators, *self._terms]
        if sum(b.shape[1] for b in blocks) == 0:
            gap = np.linalg.norm(x - self._center, axis=1)
            return gap, gap
        return distance_bounds(self._center, blocks, self._support_rows, x, iterations,
                               decide)

    def contains(self, points: ArrayLike, tol: float = 1e-9) -> np.ndarray | bool:
        """Whether points lie in ``M`` (within ``tol``), from :meth:`distance_to`.

        Parameters
        ----------
        points : array_like, shape (k, n) or (n,)
            The points.
        tol : float
            Accepted distance, ``>= 0``.

        Returns
        -------
        bool or numpy.ndarray of bool
            ``True`` unless the point is provably farther than ``tol`` from ``M``
            (its certified lower bound ``aᵀx − h(a)`` exceeds ``tol``). A member is
            never rejected: ``aᵀx ≤ h(a)`` for every ``x ∈ M`` and every ``a``. In
            3-D and more a point is iterated until it is decided, and accepted once
            a member lies within ``max(tol, CONTAIN_RTOL · scale)`` of it (a point on
            the boundary would otherwise take ever more iterations to certify):
            points farther than ``CONTAIN_RTOL · scale`` outside are rejected.
        """
        tol = as_real(tol, "tol", minimum=0.0)
        single = np.ndim(points) == 1
        if self.dim <= 2:
            out = self._gap_2d(np.atleast_2d(as_float_array(points, "points"))) <= tol
        else:
            scale = float(np.abs(self._generators).sum() + pad_norm(self._terms))
            _, lower = self._distance(self._points(points), CONTAIN_ITERATIONS,
                                      (tol, max(tol, CONTAIN_RTOL * scale)))
            out = lower <= tol
        return bool(out[0]) if single else out


    def _gap_2d(self, pts: np.ndarray) -> np.ndarray:
        """``max_{‖n‖=1} nᵀ(x − c) − h₀(n)`` for sets of dimension 1 or 2 (``h₀``: support
        of ``M − c``).

        The largest gap over :data:`CONTAIN_DIRECTIONS` angles is refined by a
        ternary search over the neighbouring angles (the gap is a smooth function of
        the angle near its maximum for a point outside). It is a lower bound of the
        distance of ``x`` to ``M`` (weak duality) and equals it at the maximizing
        angle; for a point of ``M`` it is ``≤ 0``.
        """
        if pts.ndim != 2 or pts.shape[1] != self.dim:
            raise DimensionError(f"points must have {self.dim} columns, got shape {pts.shape}",
                                 argument="points")
        rel = pts - self._center
        if self.dim == 1:
            dirs = np.array([[1.0], [-1.0]])
            return np.max(rel @ dirs.T - self._support_rows(dirs) + dirs @ self._center, axis=1)
        zero = Ellipsotope._new(np.zeros(2), self._generators, self._terms)

        def gap(theta: np.ndarray, at: np.ndarray) -> np.ndarray:
            n = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
            return np.einsum("kn,kn->k", n, at) - zero._support_rows(n)

        step = 2.0 * np.pi / CONTAIN_DIRECTIONS
        grid = np.arange(CONTAIN_DIRECTIONS) * step
        dirs = np.column_stack([np.cos(grid), np.sin(grid)])
        values = rel @ dirs.T - zero._support_rows(dirs)
        best = np.max(values, axis=1)
        # near its maximum the gap is smooth, so the grid is within ~R (π/K)²/2 of it;
        # refine the points whose sign that could change (ternary search, 40 steps)
        scale = float(np.abs(self._generators).sum() + pad_norm(self._terms)) + 1e-300
        unsure = np.flatnonzero(best > -4.0 * scale * step * step)
        if unsure.size:
            at = rel[unsure]
            lo = grid[np.argmax(values[unsure], axis=1)] - step
            hi = lo + 2.0 * step
            for _ in range(40):                  # (2/3)^40 · 2π/K ≈ 6e-10 rad
                a, b = lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0
                left = gap(a, at) < gap(b, at)
                lo, hi = np.where(left, a, lo), np.where(left, hi, b)
            best[unsure] = np.maximum(best[unsure], gap(0.5 * (lo + hi), at))
        return best


def pad_norm(terms: Sequence[np.ndarray]) -> float:
    """``Σ_j ‖L_j‖_F``: the scale of the terms."""
    return float(sum(np.sqrt(np.sum(t * t)) for t in terms))


def _columns(value: object, name: str, rows: int | None) -> np.ndarray:
    """A finite 2-D float matrix with ``rows`` rows (any when ``None``)."""
    arr = as_float_array(value, name)
    if arr.ndim == 1 and rows is not None and arr.size == rows:
        arr = arr.reshape(rows, 1)
    if arr.ndim != 2 or (rows is not None and arr.shape[0] != rows):
        want = f"({rows}, k)" if rows is not None else "2-D"
        raise DimensionError(f"{name} must have shape {want}, got {arr.shape}", argument=name)
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite (no NaN/inf)", argument=name)
    return arr.copy()
