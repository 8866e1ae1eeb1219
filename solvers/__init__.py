"""Algorithms that solve formulations: distances, planners, closed-loop simulation."""

from .continuous import ContinuousPlanner as ContinuousPlanner
from .discrete import DiscreteMaxMinPlanner as DiscreteMaxMinPlanner
from .discrete import Plan as Plan
from .discrete import PlanningError as PlanningError
from .distance import approximate_distance as approximate_distance
from .distance import approximate_distance_batch as approximate_distance_batch
from .distance import exact_distance as exact_distance
from .distance import exact_distance_batch as exact_distance_batch
