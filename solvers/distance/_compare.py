"""How much accuracy do the cheap distance approximations cost?

:func:`compare_distances` evaluates every method on every (ellipsoid, wall) pair
and tabulates, against the exact value ``d``, the absolute error ``|d̃ − d|``, the
relative error ``|d̃ − d| / d`` (over pairs with ``d > 0``), the fraction of pairs
where the method is *optimistic* (``d̃ > d``, i.e. it would let the controller
believe it is farther from the wall than it is) and the time per evaluation.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from formulations.geometry import Wall
from setnmpc.ellipsoid import Ellipsoid
from setnmpc.errors import DimensionError, InvalidInputError, InvalidTypeError
from setnmpc.validation import as_float_array

from .._markdown import markdown_table
from ._api import approximate_distance_batch, exact_distance_batch
from ._backends import backend, backend_names
from ._functions import is_exact

__all__ = ["ComparisonRow", "ComparisonTable", "compare_distances", "random_ellipsoids"]

#: A method counts as optimistic when it exceeds the exact value by more than this.
OPTIMISM_ATOL = 1e-9


@dataclass(frozen=True)
class ComparisonRow:
    """One method's errors against the exact distance and its cost."""

    method: str
    mean_abs: float
    max_abs: float
    mean_rel: float
    max_rel: float
    optimistic: float
    us_per_eval: float


@dataclass(frozen=True)
class ComparisonTable:
    """Rows per method plus the raw values (``values[method]`` has shape ``(W, B)``)."""

    rows: list[ComparisonRow]
    """One row (errors and cost) per method, in the order the methods were given."""
    exact: np.ndarray
    """``(W, B)`` exact distances of every (wall, ellipsoid) pair, the reference."""
    values: dict[str, np.ndarray]
    """``(W, B)`` distances of each method, keyed by method name."""
    exact_method: str
    """The exact method the reference came from."""

    def to_markdown(self) -> str:
        """The table as GitHub markdown (compact cells).

        Returns
        -------
        str
            One row per method: mean and max absolute and relative error,
            the share of optimistic distances (in %) and µs per distance.
        """
        header = ("method", "mean abs err", "max abs err", "mean rel err", "max rel err",
                  "optimistic", "µs / distance")
        rows = [(r.method, f"{r.mean_abs:.3g}", f"{r.max_abs:.3g}", f"{r.mean_rel:.3g}",
                 f"{r.max_rel:.3g}", f"{100 * r.optimistic:.1f} %", f"{r.us_per_eval:.3g}")
                for r in self.rows]
        return markdown_table(header, rows, padded=False)


def random_ellipsoids(n: int, rng: object = None, dim: int = 2, box: float = 4.0,
                      max_semi_axis: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random ellipsoids: centres uniform in ``[−box, box]ᵈ``, random axes.

    Parameters
    ----------
    n : int
        Number of ellipsoids.
    rng : numpy.random.Generator or int, optional
        Source of randomness (a seed is turned into a generator).
    dim : int
        Dimension ``d``.
    box : float
        Half-width of the cube the centres are drawn from.
    max_semi_axis : float
        Largest semi-axis length; each is uniform in ``[0.05, max_semi_axis]`` along
        random orthogonal axes.

    Returns
    -------
    centers : ndarray, shape (n, d)
    shapes : ndarray, shape (n, d, d)

    Raises
    ------
    ValueError
        If ``n`` is not an integer ``>= 0``, ``dim`` not one ``>= 1``, ``box`` not a
        finite number ``>= 0`` or ``max_semi_axis`` not one ``>= 0.05``.
    """
    from setnmpc.validation import as_int, as_real, as_rng

    n, dim = as_int(n, "n", minimum=0), as_int(dim, "dim", minimum=1)
    box = as_real(box, "box", minimum=0.0)
    max_semi_axis = as_real(max_semi_axis, "max_semi_axis", minimum=0.05)
    gen = as_rng(rng)
    q, _ = np.linalg.qr(gen.standard_normal((n, dim, dim)))
    semi = gen.uniform(0.05, max_semi_axis, (n, dim))
    return gen.uniform(-box, box, (n, dim)), np.einsum("bij,bj,bkj->bik", q, semi**2, q)


def _as_batch(ellipsoids: object) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(ellipsoids, tuple) and len(ellipsoids) == 2:
        centers = as_float_array(ellipsoids[0], "ellipsoids")
        if centers.ndim != 2 or len(centers) == 0:
            raise DimensionError("ellipsoids must hold at least one ellipsoid: centers of shape "
                                 f"(B, k), B >= 1, got {centers.shape}", argument="ellipsoids")
        return centers, as_float_array(ellipsoids[1], "ellipsoids")
    if isinstance(ellipsoids, (str, bytes)) or not hasattr(ellipsoids, "__iter__"):
        raise InvalidTypeError("ellipsoids must be a non-empty sequence of Ellipsoid or a "
                               "(centers, shapes) pair", argument='ellipsoids')
    items = list(ellipsoids)
    if not items or not all(isinstance(e, Ellipsoid) for e in items):
        raise InvalidTypeError("ellipsoids must be a non-empty sequence of Ellipsoid or a "
                               "(centers, shapes) pair", argument='ellipsoids')
    return np.stack([e.center for e in items]), np.stack([e.shape for e in items])


def compare_distances(ellipsoids: object, walls: Sequence[Wall],
                      methods: Sequence[str] = ("center", "ball", "sampled", "socp"),
                      exact: str = "auto", repeats: int = 3,
                      **options: object) -> ComparisonTable:
    """Tabulate each method's error against ``exact`` over all (ellipsoid, wall) pairs.

    Parameters
    ----------
    ellipsoids : sequence of Ellipsoid or (centers, shapes)
    walls : sequence of Wall
    methods : sequence of str
        Approximate (``"center"``, ``"ball"``, ``"sampled"``) or exact method names.
    exact : str
        The exact method the others are compared with (also timed as a row).
    repeats : int
        Timings are the best of this many batched evaluations.
    **options
        Passed to the approximations (e.g. ``num_samples``).

    Returns
    -------
    ComparisonTable
        One row per method, with the name of the exact method compared against.

    Raises
    ------
    TypeError
        If ``walls`` is empty or holds a non-wall, or ``options`` has a keyword no
        approximate method takes.
    DimensionError
        If ``ellipsoids`` holds no ellipsoid (``argument="ellipsoids"``).
    ValueError
        If ``repeats`` is not an integer ``>= 1`` or ``exact`` names no exact method.
    """
    from setnmpc.validation import as_int

    as_int(repeats, "repeats", minimum=1)
    if not is_exact(exact) or not isinstance(exact, str):
        raise InvalidInputError(f"exact must be an exact method name, got {exact!r}",
                                argument="exact")
    centers, shapes = _as_batch(ellipsoids)
    walls = list(walls)
    if not walls or not all(isinstance(w, Wall) for w in walls):
        raise InvalidTypeError("walls must be a non-empty sequence of Wall objects",
                               argument='walls')
    approx = set(backend_names(exact=False))
    taken = {name: backend(name).options for name in approx}
    known = {o for opts in taken.values() if opts is not None for o in opts}
    unknown = sorted(set(options) - known)
    if unknown:
        raise InvalidTypeError(f"unknown option(s) {unknown}; the approximate methods take "
                               f"{sorted(known)}", argument=unknown[0])

    def run(method: str, wall: Wall) -> np.ndarray:
        if method in approx:
            mine = {k: v for k, v in options.items()
                    if taken[method] is None or k in taken[method]}  # type: ignore[operator]
            return approximate_distance_batch(centers, shapes, wall, method, **mine).distances
        return exact_distance_batch(centers, shapes, wall, method, strict=True).distances

    def timed(method: str) -> tuple[np.ndarray, float]:
        vals = [run(method, w) for w in walls]  # also warms up compiled problems
        best = np.inf
        for _ in range(max(1, repeats)):
            start = time.perf_counter()
            for w in walls:
                run(method, w)
            best = min(best, time.perf_counter() - start)
        return np.stack(vals), best / (len(walls) * len(centers)) * 1e6

    truth, exact_us = timed(exact)
    rows, values = [], {}
    for method in [exact, *[m for m in methods if m != exact]]:
        vals, us = (truth, exact_us) if method == exact else timed(method)
        values[method] = vals
        err = np.abs(vals - truth)
        pos = truth > 0
        rel = err[pos] / truth[pos]
        rows.append(ComparisonRow(method, float(err.mean()), float(err.max()),
                                  float(rel.mean()) if rel.size else 0.0,
                                  float(rel.max()) if rel.size else 0.0,
                                  float(np.mean(vals > truth + OPTIMISM_ATOL)), us))
    return ComparisonTable(rows, truth, values, exact)
