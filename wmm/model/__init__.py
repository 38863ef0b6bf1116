"""The model layer: URDF -> Pinocchio, nonholonomic projection, task Jacobian, dynamics."""

from .drive import DifferentialDrive
from .measures import (
    RobotMeasures,
    SingularityMeasures,
    condition_number,
    determinant,
    is_near_singular,
    manipulability,
    robot_measures,
    singularity_measures,
    smallest_singular_value,
)
from .robot import DEFAULT_LOOKAHEAD, DynamicsTerms, Robot
from .urdf_info import Shape, UrdfInfo

__all__ = [
    "DEFAULT_LOOKAHEAD",
    "DifferentialDrive",
    "DynamicsTerms",
    "Robot",
    "RobotMeasures",
    "Shape",
    "SingularityMeasures",
    "UrdfInfo",
    "condition_number",
    "determinant",
    "is_near_singular",
    "manipulability",
    "robot_measures",
    "singularity_measures",
    "smallest_singular_value",
]
