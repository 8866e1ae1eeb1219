"""Decisions that do not hang on the last bit: a stated tie tolerance, a fixed order.

Two input sequences whose rewards agree to a few units in the last place are the
same decision for any purpose a controller has, yet ``argmax`` picks whichever
rounding happened to favour. Kernels of another instruction set (OpenBLAS on
another CPU, another compiler's contraction of ``a·b + c``) round differently, and
a closed loop turns such a flip into another input, then into another run.

The planners therefore choose, among the candidates whose value lies within
:data:`TIE_RTOL` (relative) of the best, the **first** in the fixed order of the
input set: sequences in lexicographic order of their indices into ``U``
(``U``'s own row order), the rule every tree planner here applies. A perturbation
far below the tolerance (1e-12 relative, about 10⁴ units in the last place) then
leaves every plan unchanged, unless two candidates lie within it of the band's edge
``best − TIE_RTOL·|best|``, which needs a coincidence of 1e-12 in a band of 1e-9.
"""

from __future__ import annotations

import numpy as np

#: Relative tolerance under which two rewards count as a tie (``1e-9``: 10⁷ units in
#: the last place of a double, far above round-off, far below any difference of
#: rewards a controller acts on).
TIE_RTOL = 1e-9


def tie_band(best: float | np.ndarray) -> float | np.ndarray:
    """The width ``TIE_RTOL · |best|`` under which a value ties with ``best``.

    Parameters
    ----------
    best : float or numpy.ndarray
        The best value(s).

    Returns
    -------
    float or numpy.ndarray
        ``TIE_RTOL · |best|`` (0 for an infinite ``best``, which ties only with itself).
    """
    band = TIE_RTOL * np.abs(best)
    return np.where(np.isfinite(band), band, 0.0) if np.ndim(band) else (
        float(band) if np.isfinite(band) else 0.0)


def first_best(values: np.ndarray, axis: int = -1) -> np.ndarray:
    """Index of the first value within :func:`tie_band` of the largest, along ``axis``.

    ``argmin_i { i : v_i ≥ max_j v_j − TIE_RTOL·|max_j v_j| }``: ``argmax`` with a
    stated tolerance and ties broken by position.

    Parameters
    ----------
    values : numpy.ndarray
        Finite values (a NaN is never chosen).
    axis : int
        The axis to choose along.

    Returns
    -------
    numpy.ndarray of int
        ``values`` with ``axis`` removed; the chosen positions.
    """
    values = np.asarray(values, dtype=float)
    best = np.max(values, axis=axis, keepdims=True)
    return np.argmax(values >= best - tie_band(best), axis=axis)
