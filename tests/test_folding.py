"""Folds against the exact unfolded sum (issue 30, item 4).

2,000 predictions of the double integrator ``x⁺ = [[1, 0.1], [0, 1]] x + (0.005, 0.1) d``,
``|d| ≤ 1`` new every step, no update: the exact per-step part is the zonotope
``Σ_k A^k b [−1, 1]`` with support ``Σ_k |nᵀ A^k b|`` (summed here in closed form of
its generators, independently of the set code). Measured (20 directions, the worst):
``"smallest"`` ×13.6 at window 10 and ×9.7 at 40; ``"adjacent"`` ×2.6 and ×1.44. The
stated factors: ``"adjacent"`` within ×3 at window 10 and ×1.6 at window 40, always
a superset; the default is kept (``learn=False`` results stay bit-identical).
"""

from __future__ import annotations

import numpy as np
import pytest

from setnmpc import Ellipsotope
from setnmpc.errors import InvalidInputError

A = np.array([[1.0, 0.1], [0.0, 1.0]])
B = np.array([[0.005], [0.1]])
STEPS = 2000


def _directions() -> np.ndarray:
    rng = np.random.default_rng(0)
    dirs = np.vstack([np.eye(2), rng.normal(size=(18, 2))])
    return dirs / np.linalg.norm(dirs, axis=1, keepdims=True)


def _exact(dirs: np.ndarray) -> np.ndarray:
    k = np.arange(STEPS)
    gens = np.stack([0.005 + 0.01 * k, np.full(STEPS, 0.1)])   # A^k b, written out
    return np.abs(dirs @ gens).sum(axis=1)


def _folded(window: int, method: str) -> Ellipsotope:
    ms = Ellipsotope(np.zeros(2))
    for _ in range(STEPS):
        ms = Ellipsotope._new(ms.center, ms.generators,
                              [A @ t for t in ms.terms] + [B]).fold(window, method=method)
    return ms


@pytest.mark.parametrize("window, factor", [(10, 3.0), (40, 1.6)])
def test_adjacent_fold_stays_within_its_stated_factor(window: int, factor: float) -> None:
    dirs = _directions()
    exact = _exact(dirs)
    ratio = _folded(window, "adjacent").support(dirs) / exact
    assert np.all(ratio >= 1.0 - 1e-9)          # a superset
    assert np.max(ratio) <= factor


def test_smallest_fold_is_the_costly_one() -> None:
    dirs = _directions()
    ratio = _folded(10, "smallest").support(dirs) / _exact(dirs)
    assert np.all(ratio >= 1.0 - 1e-9)
    assert np.max(ratio) > 10.0                  # measured 13.6: why "adjacent" exists


def test_unknown_fold_method_is_refused() -> None:
    with pytest.raises(InvalidInputError) as info:
        Ellipsotope(np.zeros(2), None, [np.eye(2), np.eye(2)]).fold(1, method="oldest")
    assert info.value.argument == "method"
