"""Ready-made problems and experiments: the walking robot and the corridor."""

from .corridor import CorridorParameters as CorridorParameters
from .corridor import CorridorScenario as CorridorScenario
from .corridor import ProgressReward as ProgressReward
from .corridor import corridor_scenario as corridor_scenario
from .corridor import unicycle_model as unicycle_model
from .plant import FigureStyle as FigureStyle
from .plant import RangeSensingExperiment as RangeSensingExperiment
from .plant import Sensor as Sensor
from .plant import SimulatedPlant as SimulatedPlant
from .walking_robot import Scenario as Scenario
from .walking_robot import WalkingRobotParameters as WalkingRobotParameters
from .walking_robot import paper_scenario as paper_scenario
from .walking_robot import walking_robot_model as walking_robot_model

__all__ = ["CorridorParameters", "CorridorScenario", "FigureStyle", "ProgressReward",
           "RangeSensingExperiment", "Scenario", "Sensor", "SimulatedPlant",
           "WalkingRobotParameters", "corridor_scenario", "paper_scenario", "unicycle_model",
           "walking_robot_model"]
