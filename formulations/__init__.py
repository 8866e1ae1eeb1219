"""Problem statements built from setnmpc objects: walls, distances, rewards, planning."""

from .geometry import HalfPlane as HalfPlane
from .geometry import Line as Line
from .geometry import Polygon as Polygon
from .geometry import Segment as Segment
from .geometry import Wall as Wall
from .geometry import Walls as Walls
from .planning import PlanningProblem as PlanningProblem
from .planning import ScheduledMeasurement as ScheduledMeasurement
from .rewards import SetReward as SetReward
from .rewards import WallFollowingReward as WallFollowingReward
from .rewards import WorstMemberReward as WorstMemberReward
