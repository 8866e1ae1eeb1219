"""Sets of Gaussian densities with a common covariance: ``{N(m, C) : m ∈ E(c, X)}``."""

from __future__ import annotations

import numpy as np

from .ellipsoid import Ellipsoid
from .ellipsotope import Ellipsotope
from .errors import InvalidInputError, InvalidTypeError
from .minkowski import Method, minkowski_sum
from .validation import as_int, as_psd, as_real, as_rng, as_vector


class GaussianSet:
    """The set of densities ``S = { N(m, C) : m ∈ E(c, X) }``.

    Parameters
    ----------
    mean_set : Ellipsoid or Ellipsotope
        The set of means (set-valued, systematic uncertainty): the paper's
        ellipsoid ``E(c, X)`` or a structured set ``c + G ξ ⊕ Σ_j E(0, L_j L_jᵀ)``
        (:class:`~setnmpc.Ellipsotope`) that carries constant errors exactly.
    cov : array_like, shape (n, n)
        The common covariance ``C`` (stochastic uncertainty), symmetric PSD.

    Raises
    ------
    TypeError
        If ``mean_set`` is neither an :class:`Ellipsoid` nor an :class:`Ellipsotope`.
    ValueError
        If ``cov`` is not symmetric PSD or does not match the dimension.
    """

    __slots__ = ("_cov", "_mean_set")

    def __init__(self, mean_set: Ellipsoid | Ellipsotope, cov: object) -> None:
        if not isinstance(mean_set, (Ellipsoid, Ellipsotope)):
            raise InvalidTypeError("mean_set must be an Ellipsoid or an Ellipsotope, got "
                                   f"{type(mean_set).__name__}", argument='mean_set')
        self._mean_set = mean_set
        self._cov = as_psd(cov, "cov", dim=mean_set.dim)
        self._cov.setflags(write=False)

    @classmethod
    def _new(cls, center: np.ndarray, shape: np.ndarray, cov: np.ndarray) -> GaussianSet:
        """The constructor's kernel: a set from arrays computed by the library itself
        (symmetric PSD up to round-off, finite, matching sizes), not checked.

        For hot internal paths only; user input goes through the constructor.
        """
        out = cls.__new__(cls)
        out._mean_set = Ellipsoid._new(center, shape)
        out._cov = np.array(0.5 * (cov + cov.T), dtype=float)
        out._cov.setflags(write=False)
        return out

    @classmethod
    def _new_structured(cls, mean_set: Ellipsotope, cov: np.ndarray) -> GaussianSet:
        """A structured set from the library's own arrays (no checks; hot paths)."""
        out = cls.__new__(cls)
        out._mean_set = mean_set
        out._cov = np.array(0.5 * (cov + cov.T), dtype=float)
        out._cov.setflags(write=False)
        return out

    @property
    def mean_set(self) -> Ellipsoid:
        """The set of means (an Ellipsoid, or an Ellipsotope when structured).

        ``E(c, X)`` for an ellipsoidal set, else the :class:`~setnmpc.Ellipsotope`
        ``c + G ξ + Σ_j L_j v_j`` (see :attr:`is_structured`).
        """
        return self._mean_set  # type: ignore[return-value]

    @property
    def is_structured(self) -> bool:
        """Whether the mean set is an :class:`~setnmpc.Ellipsotope`."""
        return isinstance(self._mean_set, Ellipsotope)

    @property
    def cov(self) -> np.ndarray:
        """The common covariance ``C``."""
        return self._cov

    @property
    def center(self) -> np.ndarray:
        """The centre ``c`` of the mean set."""
        return self._mean_set.center

    @property
    def dim(self) -> int:
        """State dimension ``n``."""
        return self._mean_set.dim

    def __repr__(self) -> str:
        return f"GaussianSet(mean_set={self._mean_set!r}, cov={self._cov.tolist()})"

    def member(self, mean: object) -> tuple[np.ndarray, np.ndarray]:
        """The member density ``N(mean, C)`` as ``(mean, C)``.

        Parameters
        ----------
        mean : array_like, shape (n,)
            A mean in the mean set ``E(c, X)`` (membership up to ``1e-9``).

        Returns
        -------
        mean : numpy.ndarray, shape (n,)
            ``mean`` as a float vector.
        cov : numpy.ndarray, shape (n, n)
            The common covariance ``C`` (read-only).

        Raises
        ------
        ValueError
            If ``mean`` is not in the mean set, has the wrong length or is not finite.
        TypeError
            If ``mean`` is not an array of numbers.
        """
        m = as_vector(mean, "mean", self.dim)
        if not self._mean_set.contains(m, tol=1e-9):
            raise InvalidInputError("mean is not in the mean set of this GaussianSet",
                                    argument='mean')
        return m, self._cov

    def member_means(self, n: int, rng: object = None) -> np.ndarray:
        """Means of ``n`` members drawn uniformly from the mean set.

        Parameters
        ----------
        n : int
            Number of means, ``>= 0``.
        rng : numpy.random.Generator, int or None, optional
            The generator, or a seed for a new one (``None``: fresh entropy).

        Returns
        -------
        numpy.ndarray, shape (n, dim)
            Points uniformly distributed in ``E(c, X)`` (on its affine hull when
            ``X`` is singular).
        """
        return self._mean_set.sample(n, as_rng(rng))

    def sample(self, n: int, rng: object = None, mean: object | None = None) -> np.ndarray:
        """``n`` draws ``x ~ N(m, C)``.

        With ``mean`` given, all draws come from that one member; otherwise each draw
        uses its own member mean drawn uniformly from the mean set.

        Parameters
        ----------
        n : int
            Number of draws, ``>= 0``.
        rng : numpy.random.Generator, int or None, optional
            The generator, or a seed for a new one (``None``: fresh entropy).
        mean : array_like, shape (dim,), optional
            The one member's mean; it must lie in the mean set.

        Returns
        -------
        numpy.ndarray, shape (n, dim)
            The draws, one per row.

        Raises
        ------
        ValueError
            If ``n`` is negative or ``mean`` is not in the mean set.
        TypeError
            If ``n`` is not an integer or ``rng`` is neither a generator, a seed nor ``None``.
        """
        n = as_int(n, "n", minimum=0)
        gen = as_rng(rng)
        means = (np.tile(self.member(mean)[0], (n, 1)) if mean is not None
                 else self.member_means(n, gen))
        val, vec = np.linalg.eigh(self._cov)
        root = vec * np.sqrt(np.clip(val, 0.0, None))
        return means + gen.standard_normal((n, self.dim)) @ root.T

    def confidence_set(self, kappa: float = 3.0, method: Method = "trace"
                       ) -> Ellipsoid:
        """Outer ellipsoid of ``E(c, X) ⊕ E(0, κ² C)``: mean set plus a κ-σ ellipse.

        Parameters
        ----------
        kappa : float, optional
            The multiple ``κ >= 0`` of the standard deviation; ``0`` gives the mean set.
        method : {"trace", "volume"}, optional
            How :func:`~setnmpc.minkowski_sum` chooses its parameter ``p`` (minimal
            trace or minimal volume of the sum).

        Returns
        -------
        Ellipsoid
            An ellipsoid that contains every point within ``κ`` standard deviations
            (in the metric of ``C``) of some mean in ``E(c, X)``.

        Raises
        ------
        ValueError
            If ``kappa`` is negative or not finite, or ``method`` is not one of the above.
        TypeError
            If ``kappa`` is not a real number (an :class:`~setnmpc.InvalidTypeError`).
        """
        kappa = as_real(kappa, "kappa", minimum=0.0)
        sigma = Ellipsoid(np.zeros(self.dim), kappa**2 * self._cov)
        if isinstance(self._mean_set, Ellipsotope):
            # exact: the κσ ellipse is one more term (an Ellipsotope, not an Ellipsoid)
            return self._mean_set.plus(sigma)  # type: ignore[return-value]
        return minkowski_sum(self._mean_set, sigma, method=method)
