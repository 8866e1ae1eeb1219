"""A fake Clarabel solve for injecting solver statuses (monkeypatch ``DistanceSOCP.solve``)."""

from __future__ import annotations

import numpy as np

from formulations.distance import SOCPResult


def fake_solve(status: str):
    """A ``DistanceSOCP.solve`` replacement that reports ``status``.

    It returns a pair 5 apart along the last axis: feasible-looking but not
    certifiable, as an inaccurate interior-point solve would.
    """
    def solve(self, centers, sqrts, **settings):
        far = centers.copy()
        far[:, -1] += 5.0
        return SOCPResult(np.full(len(centers), 5.0), centers.copy(), far, status)
    return solve
