"""Ellipsoids with positive semi-definite shape: ``E(c, X) = {c + L v : ‖v‖ ≤ 1}``.

The shape ``X`` is never inverted. All geometry goes through the eigendecomposition
``X = V diag(λ) Vᵀ`` and the square root ``L = V diag(√λ)``, so singular shapes
(rank-1 biases, states without set-valued uncertainty) are handled exactly.
"""

from __future__ import annotations

from functools import cached_property
from math import gamma, isfinite, pi

import numpy as np
from numpy.typing import ArrayLike

from .errors import DimensionError, InvalidInputError
from .validation import (
    as_float_array,
    as_indices,
    as_int,
    as_matrix,
    as_psd,
    as_real,
    as_rng,
    as_vector,
    check_finite,
    small_definite,
)

#: Eigenvalues at or below ``RANK_RTOL * λ_max`` count as zero semi-axes (negative ones
#: are clipped to zero first). ``eigh`` of a symmetric ``k × k`` matrix whose entries
#: carry round-off returns eigenvalues with an absolute error of about ``k ε λ_max``
#: (measured for ``X = F Fᵀ`` of rank below ``k ≤ 8``: at most ``3 ε λ_max``), so an
#: exactly singular direction comes back as ``±k ε λ_max``. ``1e-14 ≈ 45 ε`` sits just
#: above that noise for ``k`` up to a few tens: every semi-axis longer than
#: ``√RANK_RTOL · s_max = 1e-7 s_max`` is kept, and cutting changes the support
#: ``√(aᵀXa)`` by at most ``1e-7 s_max``, the order of its own sensitivity
#: ``√(k ε) s_max`` to the round-off of ``X``.
RANK_RTOL = 1e-14

#: Largest ``|VᵀV − I|`` entry accepted for the directions of :meth:`Ellipsoid.from_semi_axes`.
ORTHONORMAL_RTOL = 1e-8


def _small_psd(center: object, shape: object) -> tuple[np.ndarray, np.ndarray] | None:
    """``(c, X)`` accepted without an eigendecomposition, or ``None`` for the full checks.

    A finite centre and a shape that :func:`~setnmpc.validation.small_definite`
    accepts (``n ≤ 3``, definite with margin); anything else returns ``None`` and
    takes the general path, which raises the usual errors or clips round-off.
    """
    try:
        c = np.asarray(center, dtype=float)
    except (TypeError, ValueError):
        return None
    n = c.size
    if c.ndim != 1 or not isfinite(sum(c.tolist())):
        return None
    sym = small_definite(shape, n)
    if sym is None:
        return None
    return (c.copy() if c is center else c), sym


class Ellipsoid:
    """The ellipsoid ``E(c, X) = { x : (x − c)ᵀ X⁺ (x − c) ≤ 1, x − c ∈ range X }``.

    Parameters
    ----------
    center : array_like, shape (n,)
        The centre ``c``.
    shape : array_like, shape (n, n)
        Symmetric positive semi-definite shape matrix ``X``. Matrices that are
        symmetric PSD up to round-off are symmetrized and clipped.

    Raises
    ------
    ValueError
        If ``shape`` is not square, not symmetric, has a clearly negative
        eigenvalue, does not match ``center`` or either holds NaN/inf, or
        ``center`` is empty (a :class:`~setnmpc.DimensionError`: an ellipsoid has
        dimension ``n >= 1``; :meth:`zero_dimensional` is the one exception).
    """

    __slots__ = ("__dict__", "_center", "_shape")

    def __init__(self, center: object, shape: object) -> None:
        fast = _small_psd(center, shape)
        if fast is None:  # the general checks, with their error messages
            c = as_vector(center, "center")
            fast = c, as_psd(shape, "shape", dim=c.size)
            if c.size == 0:  # a slip (an empty list of coordinates), unless asked for
                raise DimensionError("an Ellipsoid needs dimension >= 1: center is empty "
                                     "(the bias set of a model without systematic error, "
                                     "nd = 0, is Ellipsoid.zero_dimensional())",
                                     argument="center")
        self._center, self._shape = fast
        self._center.setflags(write=False)
        self._shape.setflags(write=False)

    # --- constructors -------------------------------------------------------
    @classmethod
    def _new(cls, center: np.ndarray, shape: np.ndarray) -> Ellipsoid:
        """The constructor's kernel: an ellipsoid from arrays the library computed
        itself, symmetrized, not checked.

        For hot internal paths (the planner's predicted sets); user input goes
        through the constructor, which validates.
        """
        out = cls.__new__(cls)
        out._center = np.array(center, dtype=float)
        out._shape = np.array(0.5 * (shape + shape.T), dtype=float)
        out._center.setflags(write=False)
        out._shape.setflags(write=False)
        return out

    @classmethod
    def zero_dimensional(cls) -> Ellipsoid:
        """The ellipsoid of dimension 0 (one point, the origin of ``R⁰``).

        The bias set of a model without systematic error (``model.nd == 0``):
        predictions and filters of such a model take it as ``bias_set``. The
        constructor refuses an empty centre, which elsewhere is a slip.

        Returns
        -------
        Ellipsoid
            ``E((), ())``, with ``dim == 0``.
        """
        return cls._new(np.zeros(0), np.zeros((0, 0)))

    @classmethod
    def ball(cls, center: object, radius: float) -> Ellipsoid:
        """The Euclidean ball of the given radius, ``E(c, r² I)``.

        Parameters
        ----------
        center : array_like, shape (n,)
            The centre ``c``.
        radius : float
            ``r ≥ 0`` (0 gives the point ``c``).

        Returns
        -------
        Ellipsoid
            ``E(c, r² I)``.

        Raises
        ------
        InvalidInputError
            If ``center`` is not a finite vector or ``radius`` is not a finite
            number ``>= 0`` (an :class:`~setnmpc.InvalidTypeError` for a non-number).
        """
        c = as_vector(center, "center")
        r = as_real(radius, "radius", minimum=0.0)
        return cls(c, r**2 * np.eye(c.size))

    @classmethod
    def point(cls, center: object) -> Ellipsoid:
        """The degenerate ellipsoid ``E(c, 0)`` holding one point.

        Parameters
        ----------
        center : array_like, shape (n,)
            The point ``c``.

        Returns
        -------
        Ellipsoid
            ``E(c, 0)``, of rank 0.
        """
        c = as_vector(center, "center")
        return cls(c, np.zeros((c.size, c.size)))

    @classmethod
    def from_semi_axes(cls, center: object, semi_axes: object,
                       directions: object | None = None) -> Ellipsoid:
        """``E(c, V diag(s²) Vᵀ)`` from semi-axis lengths ``s`` and directions ``V``.

        Parameters
        ----------
        center : array_like, shape (n,)
        semi_axes : array_like, shape (n,)
            Lengths ``sᵢ >= 0``.
        directions : array_like, shape (n, n), optional
            Orthonormal columns ``vᵢ`` (default: the coordinate axes).

        Raises
        ------
        InvalidInputError
            If a length is negative or the directions are not orthonormal:
            ``max |VᵀV − I| > ORTHONORMAL_RTOL`` (``VᵀV`` is scale-free, so this
            tolerance is relative to the unit length the columns must have).
        """
        c = as_vector(center, "center")
        s = as_vector(semi_axes, "semi_axes", dim=c.size)
        if np.any(s < 0):
            raise InvalidInputError("semi_axes must be >= 0", argument="semi_axes")
        if directions is None:
            v = np.eye(c.size)
        else:
            v = as_matrix(directions, "directions", c.size, c.size)
            # not orthonormal: V diag(s²) Vᵀ would have other semi-axes than s
            off = float(np.max(np.abs(v.T @ v - np.eye(c.size)))) if v.size else 0.0
            if off > ORTHONORMAL_RTOL:
                raise InvalidInputError(
                    "directions must have orthonormal columns (largest entry of "
                    f"|VᵀV − I| is {off:.3g}, more than {ORTHONORMAL_RTOL:g})",
                    argument="directions")
        return cls(c, (v * s**2) @ v.T)

    # --- basic attributes -----------------------------------------------------
    @property
    def center(self) -> np.ndarray:
        """The centre ``c``, shape ``(n,)``."""
        return self._center

    @property
    def shape(self) -> np.ndarray:
        """The shape matrix ``X``, shape ``(n, n)``."""
        return self._shape

    @property
    def dim(self) -> int:
        """The dimension ``n`` of the space."""
        return self._center.size

    @cached_property
    def _eig(self) -> tuple[np.ndarray, np.ndarray]:
        val, vec = np.linalg.eigh(self._shape)
        val = np.clip(val, 0.0, None)
        cut = RANK_RTOL * (val[-1] if val.size else 0.0)
        val = np.where(val > cut, val, 0.0)
        order = np.argsort(val)[::-1]
        return val[order], vec[:, order]

    @property
    def semi_axes(self) -> np.ndarray:
        """Semi-axis lengths ``√λᵢ``, largest first (zeros for singular directions)."""
        return np.sqrt(self._eig[0])

    @property
    def axes(self) -> np.ndarray:
        """Unit principal directions as columns, matching :attr:`semi_axes`."""
        return self._eig[1]

    @property
    def sqrt(self) -> np.ndarray:
        """Square root ``L = V diag(√λ)`` with ``L Lᵀ = X`` (never a Cholesky factor)."""
        return self._eig[1] * np.sqrt(self._eig[0])

    @property
    def rank(self) -> int:
        """Number of non-zero semi-axes."""
        return int(np.count_nonzero(self._eig[0]))

    @property
    def trace(self) -> float:
        """``tr X``, the sum of squared semi-axes."""
        return float(np.trace(self._shape))

    @property
    def volume(self) -> float:
        """Lebesgue volume ``π^{n/2}/Γ(n/2+1) · √det X`` (zero when singular)."""
        n = self.dim
        return float(pi ** (n / 2) / gamma(n / 2 + 1) * np.prod(self.semi_axes))

    def __repr__(self) -> str:
        return f"Ellipsoid(center={self._center.tolist()}, shape={self._shape.tolist()})"

    # --- exact operations -----------------------------------------------------
    def affine(self, A: object, b: object | None = None) -> Ellipsoid:
        """Image under ``x ↦ A x + b``: ``E(A c + b, A X Aᵀ)`` (exact).

        Parameters
        ----------
        A : array_like, shape (k, n), or float
            The linear map; it may be rectangular, and a scalar scales the ellipsoid.
        b : array_like, shape (k,), optional
            The offset (default none).

        Returns
        -------
        Ellipsoid
            ``E(A c + b, A X Aᵀ)`` in ``k`` dimensions.

        Raises
        ------
        InvalidInputError
            If ``A`` does not have ``n`` columns or ``b`` is not of length ``k`` (a
            :class:`~setnmpc.DimensionError`), or either holds NaN/inf.
        """
        a = as_float_array(A, "A")
        if a.ndim == 0:
            a = float(a) * np.eye(self.dim)
        a = as_matrix(a, "A", cols=self.dim)
        c = a @ self._center
        if b is not None:
            c = c + as_vector(b, "b", dim=a.shape[0])
        return Ellipsoid(c, a @ self._shape @ a.T)

    def translate(self, offset: ArrayLike) -> Ellipsoid:
        """``E(c + offset, X)``.

        Parameters
        ----------
        offset : array_like, shape (n,)
            The translation.

        Returns
        -------
        Ellipsoid
            The translated ellipsoid, same shape.

        Raises
        ------
        InvalidInputError
            If ``offset`` is not a finite vector of length ``n``.
        """
        return Ellipsoid(self._center + as_vector(offset, "offset", self.dim), self._shape)

    def _rows(self, value: ArrayLike, name: str) -> tuple[np.ndarray, bool]:
        """``value`` as finite rows of length ``n``, and whether it was one vector."""
        arr = as_float_array(value, name)
        single = arr.ndim == 1
        arr = np.atleast_2d(arr)
        if arr.ndim != 2 or arr.shape[1] != self.dim:
            raise InvalidInputError(f"{name} must have shape ({self.dim},) or (k, {self.dim}), "
                                    f"got {np.shape(value)}", argument=name)
        return check_finite(arr, name), single

    def support(self, direction: ArrayLike) -> np.ndarray | float:
        """Support function ``h(a) = max_{x∈E} aᵀx = aᵀc + √(aᵀXa)`` (exact).

        Parameters
        ----------
        direction : array_like, shape (n,) or (k, n)
            One direction ``a`` or ``k`` of them as rows (need not be unit).

        Returns
        -------
        float or ndarray, shape (k,)
            ``h(a)`` for one direction, or one value per row.

        Raises
        ------
        InvalidInputError
            If ``direction`` has the wrong shape or holds NaN/inf.
        """
        a, single = self._rows(direction, "direction")
        quad = np.einsum("ki,ij,kj->k", a, self._shape, a)
        val = a @ self._center + np.sqrt(np.clip(quad, 0.0, None))
        return float(val[0]) if single else val

    def support_point(self, direction: ArrayLike) -> np.ndarray:
        """A maximiser ``c + X a / √(aᵀXa)`` of ``aᵀx`` over ``E`` (the centre if ``Xa = 0``).

        Parameters
        ----------
        direction : array_like, shape (n,)
            The direction ``a``.

        Returns
        -------
        ndarray, shape (n,)
            A point of ``E`` where ``aᵀx`` attains ``h(a)``.

        Raises
        ------
        InvalidInputError
            If ``direction`` is not a finite vector of length ``n``.
        """
        a = as_vector(direction, "direction", self.dim)
        xa = self._shape @ a
        norm = np.sqrt(max(float(a @ xa), 0.0))
        return self._center + (xa / norm if norm > 0 else 0.0)

    def project(self, indices: object) -> Ellipsoid:
        """Projection onto coordinates: ``E(P c, P X Pᵀ)`` with ``P`` selecting ``indices``.

        Parameters
        ----------
        indices : sequence of int
            Distinct coordinates ``0..n − 1``, in the order wanted.

        Returns
        -------
        Ellipsoid
            The image of ``E`` under the coordinate selection (exact).

        Raises
        ------
        InvalidInputError
            If ``indices`` is empty, repeats a coordinate or lies outside
            ``0..n − 1``; an :class:`~setnmpc.InvalidTypeError` if an index is not
            an integer (``1.5`` is not truncated).
        """
        idx = np.array(as_indices(indices, "indices", size=self.dim), dtype=int)
        return Ellipsoid(self._center[idx], self._shape[np.ix_(idx, idx)])

    def contains(self, points: ArrayLike, tol: float = 1e-9) -> np.ndarray | bool:
        """Membership test ``(x − c)ᵀ X⁺ (x − c) ≤ 1`` with tolerance.

        A point counts as inside when it lies in ``E`` enlarged by ``tol`` relative
        to the largest semi-axis (at least ``tol`` absolute): along a zero semi-axis
        the offset must be below that absolute slack.

        Parameters
        ----------
        points : array_like, shape (n,) or (k, n)
            One point or ``k`` points as rows.
        tol : float
            The relative slack (default ``1e-9``), finite and ``>= 0``.

        Returns
        -------
        bool or ndarray of bool, shape (k,)
            Membership of the point, or of each row.

        Raises
        ------
        InvalidInputError
            If ``points`` has the wrong shape or holds NaN/inf, or ``tol`` is not a
            finite number ``>= 0`` (NaN would answer False for every point).
        """
        pts, single = self._rows(points, "points")
        tol = as_real(tol, "tol", minimum=0.0)
        val, vec = self._eig
        z = (pts - self._center) @ vec
        slack = tol * max(1.0, float(np.sqrt(val[0])) if val.size else 0.0)
        pos = val > 0
        radial = np.sqrt(np.sum(z[:, pos] ** 2 / val[pos], axis=1)) if pos.any() else 0.0
        # Distance outside along the non-degenerate axes, scaled back to length.
        scale = np.sqrt(val[0]) if pos.any() else 0.0
        inside_range = np.all(np.abs(z[:, ~pos]) <= slack, axis=1)
        inside = (radial - 1.0) * scale <= slack
        result = inside & inside_range
        return bool(result[0]) if single else result

    def axis_points(self, m: int) -> np.ndarray:
        """Points on the principal axes: the centre, then ``c ± (k/m) sᵢ vᵢ``, ``k = 1..m``.

        Zero-length axes give copies of the centre, so the layout does not depend on
        the rank.

        Parameters
        ----------
        m : int
            Points per half-axis, ``>= 1``.

        Returns
        -------
        ndarray, shape (1 + 2 m n, n)
            The centre, then axis by axis ``c + (k/m) sᵢ vᵢ`` for ``k = 1..m`` and
            ``c − (k/m) sᵢ vᵢ`` for ``k = 1..m``.

        Raises
        ------
        InvalidInputError
            If ``m`` is not an integer ``>= 1``.
        """
        m = as_int(m, "m", minimum=1)
        steps = np.arange(1, m + 1) / m
        offsets = self.sqrt.T  # row i: s_i v_i
        signed = np.concatenate([steps, -steps])  # (2m,)
        pts = self._center + (signed[None, :, None] * offsets[:, None, :]).reshape(-1, self.dim)
        return np.vstack([self._center, pts])

    def boundary(self, num: int = 100) -> np.ndarray:
        """``num`` points ``c + L [cos θ, sin θ]`` on the boundary of a 2-D ellipsoid.

        Parameters
        ----------
        num : int
            Number of points (``>= 3``), at even angles ``θ``.

        Returns
        -------
        ndarray, shape (num, 2)
            The boundary points, counter-clockwise in ``θ``.

        Raises
        ------
        InvalidInputError
            If the ellipsoid is not 2-D (project it first) or ``num`` is not an
            integer ``>= 3``.
        """
        if self.dim != 2:
            raise InvalidInputError(f"boundary() needs a 2-D ellipsoid, this one is {self.dim}-D; "
                                    "project() it first")
        num = as_int(num, "num", minimum=3)
        theta = np.linspace(0.0, 2.0 * np.pi, num, endpoint=False)
        return self._center + np.column_stack([np.cos(theta), np.sin(theta)]) @ self.sqrt.T

    def sample(self, n: int, rng: object = None) -> np.ndarray:
        """``n`` points uniformly distributed in ``E`` (on its affine hull when singular).

        Draws uniformly in the unit ball of dimension ``r = rank X`` and maps by the
        non-zero columns of ``L``.

        Parameters
        ----------
        n : int
            Number of points, ``>= 0``.
        rng : numpy.random.Generator, int or None
            The random source or a seed (never numpy's global state).

        Returns
        -------
        ndarray, shape (n, dim)
            The samples as rows.

        Raises
        ------
        InvalidInputError
            If ``n`` is not an integer ``>= 0``, or ``rng`` is neither a Generator,
            an int nor None (an :class:`~setnmpc.InvalidTypeError`).
        """
        n = as_int(n, "n", minimum=0)
        gen = as_rng(rng)
        r = self.rank
        if r == 0:
            return np.tile(self._center, (n, 1))
        g = gen.standard_normal((n, r))
        g /= np.linalg.norm(g, axis=1, keepdims=True)
        radius = gen.random(n) ** (1.0 / r)
        return self._center + (g * radius[:, None]) @ self.sqrt[:, :r].T
