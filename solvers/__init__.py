"""Algorithms that solve formulations: distances, planners, closed-loop simulation."""

from .campaign import run_campaign as run_campaign
from .closed_loop import CONTROLLERS as CONTROLLERS
from .closed_loop import ClosedLoopSettings as ClosedLoopSettings
from .closed_loop import simulate as simulate
from .closed_loop_plots import plot_closed_loop as plot_closed_loop
from .continuous import ContinuousPlanner as ContinuousPlanner
from .discrete import DiscreteMaxMinPlanner as DiscreteMaxMinPlanner
from .discrete import Plan as Plan
from .discrete import PlanningError as PlanningError
from .distance import approximate_distance as approximate_distance
from .distance import approximate_distance_batch as approximate_distance_batch
from .distance import exact_distance as exact_distance
from .distance import exact_distance_batch as exact_distance_batch
from .presets import load_scenario as load_scenario
