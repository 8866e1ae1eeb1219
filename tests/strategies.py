"""Hypothesis strategies shared by the property tests: random (possibly singular) PSD shapes."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st


def random_psd(rng: np.random.Generator, n: int, rank: int | None = None,
               scale: float = 1.0) -> np.ndarray:
    """A random PSD matrix of the given rank (full rank when ``rank`` is None)."""
    r = n if rank is None else rank
    factor = rng.standard_normal((n, r)) * scale
    return factor @ factor.T


@st.composite
def psd_pairs(draw, min_dim: int = 2, max_dim: int = 5):
    """``(rng, n, X1, X2)`` with random ranks (0 < rank ≤ n for at least one summand)."""
    n = draw(st.integers(min_dim, max_dim))
    seed = draw(st.integers(0, 2**32 - 1))
    rank1 = draw(st.integers(1, n))
    rank2 = draw(st.integers(1, n))
    rng = np.random.default_rng(seed)
    return rng, n, random_psd(rng, n, rank1), random_psd(rng, n, rank2)
