"""Ready-made problems and experiments: the walking robot, the corridor, the lane, the room.

The walking robot is the experiment of Hekler et al. [1]_ (its dynamics are the
paper's eq. 3, its reward the paper's eq. 18); the corridor is this toolkit's own.

References
----------
.. [1] A. Hekler, D. Lyons, B. Noack and U. D. Hanebeck, "Nonlinear model predictive
   control considering stochastic and systematic uncertainties with sets of
   densities", Proc. IEEE International Conference on Control Applications (CCA),
   2010.
"""

from . import corridor as _corridor
from . import lane as _lane
from . import room as _room
from . import walking_robot as _walking_robot
from .corridor import CorridorParameters as CorridorParameters
from .corridor import CorridorScenario as CorridorScenario
from .corridor import ProgressReward as ProgressReward
from .corridor import corridor_scenario as corridor_scenario
from .corridor import unicycle_model as unicycle_model
from .figure import FigureStyle as FigureStyle
from .lane import LaneParameters as LaneParameters
from .lane import LaneScenario as LaneScenario
from .lane import bicycle_model as bicycle_model
from .lane import lane_scenario as lane_scenario
from .plant import RangeSensingExperiment as RangeSensingExperiment
from .plant import Sensor as Sensor
from .plant import SimulatedPlant as SimulatedPlant
from .preset import ScenarioPreset as ScenarioPreset
from .room import RoomParameters as RoomParameters
from .room import RoomScenario as RoomScenario
from .room import room_model as room_model
from .room import room_scenario as room_scenario
from .walking_robot import Scenario as Scenario  # the former name of WalkingRobot
from .walking_robot import WalkingRobot as WalkingRobot
from .walking_robot import WalkingRobotParameters as WalkingRobotParameters
from .walking_robot import paper_scenario as paper_scenario
from .walking_robot import walking_robot_model as walking_robot_model

#: Every shipped preset by name; ``solvers.experiments`` registers them.
PRESETS: dict[str, ScenarioPreset] = {**_walking_robot.PRESETS, **_corridor.PRESETS,
                                        **_lane.PRESETS, **_room.PRESETS}
#: The preset used when none is named.
DEFAULT_PRESET = "paper"

__all__ = [
           "DEFAULT_PRESET",
           "PRESETS",
           "CorridorParameters",
           "CorridorScenario",
           "FigureStyle",
           "LaneParameters",
           "LaneScenario",
           "ProgressReward",
           "RangeSensingExperiment",
           "RoomParameters",
           "RoomScenario",
           "ScenarioPreset",
           "Sensor",
           "SimulatedPlant",
           "WalkingRobot",
           "WalkingRobotParameters",
           "bicycle_model",
           "corridor_scenario",
           "lane_scenario",
           "paper_scenario",
           "room_model",
           "room_scenario",
           "unicycle_model",
           "walking_robot_model",
]
