"""What every path of the nonlinear prediction returns: :class:`BatchPrediction`."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..densities import GaussianSet
from ..ellipsoid import Ellipsoid


class BatchPrediction(NamedTuple):
    """The nonlinear prediction of ``B`` sets of densities (see :func:`predict_batch`)."""

    centers: np.ndarray
    """``(B, n)`` predicted centres ``c⁺ = b``."""
    shapes: np.ndarray
    """``(B, n, n)`` predicted mean-set shapes ``X⁺``."""
    covs: np.ndarray
    """``(B, n, n)`` predicted covariances ``C⁺``."""
    residuals: np.ndarray
    """``(B,)`` largest fit residual ``max_j ‖a(z_j) − b − A(x_j − c) − B_d(d_j − d̂)‖``."""
    A: np.ndarray
    """``(B, n, n)`` fitted state matrices."""
    B_d: np.ndarray
    """``(B, n, nd)`` fitted systematic-error matrices."""
    B_w: np.ndarray
    """``(B, n, nw)`` noise matrices ``∂a/∂w`` at the centre."""
    remainders: np.ndarray | None = None
    """``(B, n)`` componentwise bounds ``r_k`` of the linearization error over the
    joint set (only with ``inflate=True``; see ``setnmpc.remainder``)."""

    def state_set(self, index: int = 0) -> GaussianSet:
        """The predicted set of densities ``(E(c⁺, X⁺), C⁺)`` of one batch item.

        Parameters
        ----------
        index : int
            The batch item (default the first).

        Returns
        -------
        GaussianSet
            Built from ``centers[index]``, ``shapes[index]`` and ``covs[index]``.
        """
        return GaussianSet(Ellipsoid(self.centers[index], self.shapes[index]),
                           self.covs[index])
