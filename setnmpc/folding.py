"""How a structured mean set keeps a bounded number of exact terms: the folds.

A fold replaces terms ``L_i`` by one outer ellipsoid of their Minkowski sum, the
trace-optimal ``(Σ_i p_i)(Σ_i L_i L_iᵀ / p_i)`` with ``p_i = ‖L_i‖_F`` (sound for any
positive weights: Cauchy–Schwarz on the support ``Σ_i ‖L_iᵀ n‖``). Which terms are
folded decides what it costs:

- ``"smallest"`` (the default, the filter's results since it was written): the
  smallest terms, enough to leave ``window``, into one (placed first). When one term
  arrives per step this adds the newest terms to whatever was folded before; on a
  system whose old terms grow and turn (a double integrator
  ``x⁺ = [[1, 0.1], [0, 1]] x + (0.005, 0.1) d``) the per-step part's support is
  inflated up to ×13.6 after 2,000 predictions and ×48 after 10⁴ (window 10);
- ``"adjacent"``: terms stay in the order they arrived; the two *neighbouring* terms
  (similar in age, hence in shape) with the smallest joint norm are merged, until
  ``window`` are left. On the same system: ×2.6 (window 10), ×1.44 (window 40) after
  2,000 predictions, ×8.5 and ×3.6 after 10⁴ (``tests/test_folding.py`` checks the
  2,000-step factors against the exact unfolded sum).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

FOLD_METHODS = ("smallest", "adjacent")


def merged_root(blocks: Sequence[np.ndarray], norms: np.ndarray, dim: int) -> np.ndarray:
    """A root of the trace-optimal outer sum of ``blocks`` (weights ``norms > 0``).

    ``(Σ p_i)(Σ L_i L_iᵀ / p_i)`` has the root ``√(Σ p_i) [L_i / √p_i]``, reduced to at
    most ``dim`` columns by an SVD (an exact change of root: the same ``L Lᵀ``).
    """
    mat = (np.hstack([b / np.sqrt(p) for b, p in zip(blocks, norms, strict=True)])
           if len(blocks) else np.zeros((dim, 1)))
    root = np.sqrt(float(np.sum(norms)) if len(blocks) else 0.0) * mat
    if root.shape[1] > dim:
        u, sv, _ = np.linalg.svd(root, full_matrices=False)
        root = u * sv
    return root


def fold_smallest(foldable: list[np.ndarray], window: int, norms: np.ndarray,
                  dim: int) -> list[np.ndarray]:
    """The smallest terms, enough to leave ``window``, folded into one (first)."""
    order = np.argsort(norms, kind="stable")
    count = len(foldable) - window + 1
    fold_idx = {int(i) for i in order[:count]}
    chosen = sorted(i for i in fold_idx if norms[i] > 0.0)
    root = merged_root([foldable[i] for i in chosen], norms[chosen], dim)
    rest = [t for i, t in enumerate(foldable) if i not in fold_idx]
    return ([root] if np.any(root) else []) + rest


def fold_adjacent(foldable: list[np.ndarray], window: int, norms: np.ndarray,
                  dim: int, weigh: np.ndarray | None) -> list[np.ndarray]:
    """Merge neighbouring terms (smallest joint norm first) until ``window`` are left."""
    terms, sizes = list(foldable), list(norms)
    while len(terms) > window:
        pair = np.array(sizes[:-1]) + np.array(sizes[1:])
        i = int(np.argmin(pair))
        live = [j for j in (i, i + 1) if sizes[j] > 0.0]
        root = merged_root([terms[j] for j in live], np.array([sizes[j] for j in live]), dim)
        full = float(np.linalg.norm(root))
        part = full if weigh is None else float(np.linalg.norm(weigh @ root))
        terms[i:i + 2] = [root]
        sizes[i:i + 2] = [part if part > 0.0 else 1e-12 * full]
    return [t for t in terms if np.any(t)]
