"""setnmpc: Nonlinear Model Predictive Control with sets of densities.

The state is a set of Gaussians ``{N(m, C) : m ∈ E(c, X)}``: a common covariance
for stochastic noise and an ellipsoid of means for bounded systematic errors.
"""

from .densities import GaussianSet as GaussianSet
from .ellipsoid import Ellipsoid as Ellipsoid
from .minkowski import minkowski_sum as minkowski_sum
from .prediction import predict_linear as predict_linear

__version__ = "0.1.0"

__all__ = ["Ellipsoid", "GaussianSet", "minkowski_sum", "predict_linear"]
