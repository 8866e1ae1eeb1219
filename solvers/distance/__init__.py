"""Distances between ellipsoids and walls: exact backends and approximations.

Exact: closed forms (half-planes, lines), edges and the separating-direction dual
(2-D segments and polygons), the cvxpy + Clarabel SOCP (any convex wall), and
``"auto"``, the fastest backend that accepts the wall. Approximate: centre,
bounding ball, sampled boundary. :func:`distance_function` turns a method name
into the batched call a planner's reward uses.
"""

from ._api import DistanceAccuracyWarning as DistanceAccuracyWarning
from ._api import DistanceBatch as DistanceBatch
from ._api import DistanceSolverError as DistanceSolverError
from ._api import approximate_distance as approximate_distance
from ._api import approximate_distance_batch as approximate_distance_batch
from ._api import exact_distance as exact_distance
from ._api import exact_distance_batch as exact_distance_batch
from ._backends import DistanceBackend as DistanceBackend
from ._backends import backend as backend
from ._backends import backend_names as backend_names
from ._backends import exact_backends_for as exact_backends_for
from ._backends import register_backend as register_backend
from ._compare import ComparisonTable as ComparisonTable
from ._compare import compare_distances as compare_distances
from ._compare import random_ellipsoids as random_ellipsoids
from ._functions import CountingDistance as CountingDistance
from ._functions import distance_function as distance_function
from ._functions import exact_methods as exact_methods
from ._functions import is_exact as is_exact
