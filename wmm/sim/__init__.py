"""The simulation layer: closed-loop RK4 integration of the reduced dynamics."""

from ..signals import StopSimulation
from .simulator import ReferenceSource, Simulator
from .trajectory import STATUSES, Trajectory

__all__ = ["STATUSES", "ReferenceSource", "Simulator", "StopSimulation", "Trajectory"]
