"""Algorithms that solve formulations, in three rooms: distance ← planning ← experiments.

* :mod:`solvers.distance` — exact and approximate ellipsoid-to-wall distances;
* :mod:`solvers.planning` — the discrete max–min and the continuous planners;
* :mod:`solvers.experiments` — closed loop, campaigns, figures, the ``setnmpc`` command.
"""

from .distance import approximate_distance as approximate_distance
from .distance import approximate_distance_batch as approximate_distance_batch
from .distance import exact_distance as exact_distance
from .distance import exact_distance_batch as exact_distance_batch
from .experiments import CONTROLLERS as CONTROLLERS
from .experiments import ClosedLoopLog as ClosedLoopLog
from .experiments import ClosedLoopSettings as ClosedLoopSettings
from .experiments import load_scenario as load_scenario
from .experiments import plot_closed_loop as plot_closed_loop
from .experiments import register_controller as register_controller
from .experiments import register_scenario as register_scenario
from .experiments import run_campaign as run_campaign
from .experiments import simulate as simulate
from .planning import ContinuousPlanner as ContinuousPlanner
from .planning import DiscreteMaxMinPlanner as DiscreteMaxMinPlanner
from .planning import Plan as Plan
from .planning import PlanningError as PlanningError
