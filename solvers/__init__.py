"""Algorithms that solve formulations: distances, planners, closed-loop simulation."""

from .distance import approximate_distance as approximate_distance
from .distance import approximate_distance_batch as approximate_distance_batch
from .distance import exact_distance as exact_distance
from .distance import exact_distance_batch as exact_distance_batch
