"""wmm: planning and control of wheeled mobile manipulators.

An implementation of ASME IMECE2014-38639, "Redundancy Resolution for
Singularity Avoidance of Wheeled Mobile Manipulators", on Pinocchio, python-fcl
and pymoo. See README.md and docs/ for the layers and their conventions.
"""

from .errors import (
    ConfigurationError,
    ControlError,
    ModelError,
    PlanningError,
    RedundancyError,
    ScenarioError,
    SimulationError,
    ViewerError,
    WmmError,
)
from .model import DynamicsTerms, Robot, singularity_measures
from .resources import example_robot_data_share, paper_urdf, resolve_robot_path

__version__ = "0.1.0"

__all__ = [
    "ConfigurationError",
    "ControlError",
    "DynamicsTerms",
    "ModelError",
    "PlanningError",
    "RedundancyError",
    "Robot",
    "ScenarioError",
    "SimulationError",
    "ViewerError",
    "WmmError",
    "__version__",
    "example_robot_data_share",
    "paper_urdf",
    "resolve_robot_path",
    "singularity_measures",
]
