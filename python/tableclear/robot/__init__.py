"""The robot: model file (arm, base, gripper, tray) and arm kinematics."""

from tableclear.robot.kinematics import (
    ArmKinematics,
    ChainKinematics,
    IkSolutions,
    Kinematics,
    kinematics_of,
)
from tableclear.robot.model import RobotModel, default_robot, load_robot

__all__ = [
    "ArmKinematics",
    "ChainKinematics",
    "IkSolutions",
    "Kinematics",
    "RobotModel",
    "default_robot",
    "kinematics_of",
    "load_robot",
]
