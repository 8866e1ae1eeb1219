"""Problem statements built from setnmpc objects: walls, distances, rewards, planning.

The rewards and the planning problem are those of Hekler et al. [1]_ (the set
reward of its Sec. IV, the wall-following reward of its eq. 18, the cumulative
reward of its eq. 17); docstrings that cite an equation by number mean [1]_. The
scheduled measurement updates of :class:`~formulations.PlanningProblem` may use the combined
gain of Noack et al. [2]_.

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

from .geometry import CAPABILITIES as CAPABILITIES
from .geometry import HALFSPACE as HALFSPACE
from .geometry import HYPERPLANE as HYPERPLANE
from .geometry import INEQUALITIES as INEQUALITIES
from .geometry import VERTICES as VERTICES
from .geometry import HalfPlane as HalfPlane
from .geometry import Line as Line
from .geometry import Polygon as Polygon
from .geometry import Segment as Segment
from .geometry import Wall as Wall
from .geometry import Walls as Walls
from .moving import MovingWall as MovingWall
from .moving import is_moving as is_moving
from .moving import translated as translated
from .moving import wall_at as wall_at
from .navigation_rewards import ClearanceReward as ClearanceReward
from .navigation_rewards import GoalReward as GoalReward
from .planning import ObstacleOverlapWarning as ObstacleOverlapWarning
from .planning import PlanningProblem as PlanningProblem
from .planning import ScheduledMeasurement as ScheduledMeasurement
from .polygon import PlanarView as PlanarView
from .polygon import planar_view as planar_view
from .reward_base import SumReward as SumReward
from .reward_forms import symbolic_form as symbolic_form
from .reward_forms import symbolic_mismatch as symbolic_mismatch
from .rewards import SetReward as SetReward
from .rewards import WallFollowingReward as WallFollowingReward
from .rewards import WorstMemberReward as WorstMemberReward
from .rewards import wall_depths as wall_depths
