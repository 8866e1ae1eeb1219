"""setnmpc: Nonlinear Model Predictive Control with sets of densities.

The state is a set of Gaussians ``{N(m, C) : m ∈ E(c, X)}``: a common covariance
for stochastic noise and an ellipsoid of means for bounded systematic errors.

The method (prediction of a set of densities, the outer Minkowski sum, the max–min
reward) is that of Hekler et al. [1]_; the combined gain of the measurement update
(:func:`update` with ``gain="combined"``) follows Noack et al. [2]_. Docstrings
that cite an equation by number ("Hekler et al. 2010, eq. 10") mean [1]_.

References
----------
.. [1] A. Hekler, D. Lyons, B. Noack and U. D. Hanebeck, "Nonlinear model predictive
   control considering stochastic and systematic uncertainties with sets of
   densities", Proc. IEEE International Conference on Control Applications (CCA),
   2010.
.. [2] B. Noack, F. Pfaff and U. D. Hanebeck, "Optimal Kalman gains for combined
   stochastic and set-membership state estimation", Proc. IEEE Conference on
   Decision and Control (CDC), 2012.
"""

from . import dompc as dompc  # registers Model.from_dompc (do-mpc itself loads lazily)
from .densities import GaussianSet as GaussianSet
from .ellipsoid import Ellipsoid as Ellipsoid
from .ellipsotope import Ellipsotope as Ellipsotope
from .errors import BatchError as BatchError
from .errors import CampaignError as CampaignError
from .errors import DimensionError as DimensionError
from .errors import InvalidInputError as InvalidInputError
from .errors import InvalidTypeError as InvalidTypeError
from .errors import MissingDependencyError as MissingDependencyError
from .errors import PlanningError as PlanningError
from .errors import SetnmpcError as SetnmpcError
from .errors import SolverError as SolverError
from .estimation import BiasAugmentedEKF as BiasAugmentedEKF
from .estimation import EstimateLost as EstimateLost
from .estimation import EstimateLostWarning as EstimateLostWarning
from .estimation import SetOfDensitiesFilter as SetOfDensitiesFilter
from .minkowski import minkowski_sum as minkowski_sum
from .model import Model as Model
from .ode import OdeModel as OdeModel
from .prediction import BatchPrediction as BatchPrediction
from .prediction import predict as predict
from .prediction import predict_batch as predict_batch
from .prediction import predict_linear as predict_linear
from .structured_filter import StructuredSetFilter as StructuredSetFilter
from .systematic import Box as Box
from .systematic import Constant as Constant
from .systematic import Drift as Drift
from .systematic import PerStep as PerStep
from .update import BatchUpdate as BatchUpdate
from .update import update as update
from .update import update_batch as update_batch

__version__ = "0.1.0"

__all__ = [
    "BatchError",
    "BatchPrediction",
    "BatchUpdate",
    "BiasAugmentedEKF",
    "Box",
    "CampaignError",
    "Constant",
    "DimensionError",
    "Drift",
    "Ellipsoid",
    "Ellipsotope",
    "EstimateLost",
    "EstimateLostWarning",
    "GaussianSet",
    "InvalidInputError",
    "InvalidTypeError",
    "MissingDependencyError",
    "Model",
    "OdeModel",
    "PerStep",
    "PlanningError",
    "SetOfDensitiesFilter",
    "SetnmpcError",
    "SolverError",
    "StructuredSetFilter",
    "minkowski_sum",
    "predict",
    "predict_batch",
    "predict_linear",
    "update",
    "update_batch",
]
