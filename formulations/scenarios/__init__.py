"""Ready-made problems."""

from .walking_robot import Scenario as Scenario
from .walking_robot import WalkingRobotParameters as WalkingRobotParameters
from .walking_robot import paper_scenario as paper_scenario
from .walking_robot import walking_robot_model as walking_robot_model

__all__ = ["Scenario", "WalkingRobotParameters", "paper_scenario", "walking_robot_model"]
