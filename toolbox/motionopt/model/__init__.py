"""Robot definitions: a URDF reference plus actuator, friction and contact data (`models/<robot>/robot.yaml`)."""

from .robot import Actuators, Contact, RobotModel, Sole
from .loader import load_robot, resolve_robot_dir

__all__ = ["Actuators", "Contact", "RobotModel", "Sole", "load_robot", "resolve_robot_dir"]
