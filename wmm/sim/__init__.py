"""The simulation layer: closed-loop RK4 integration of the reduced dynamics."""

from .simulator import ReferenceSource, Simulator, StopSimulation
from .trajectory import STATUSES, Trajectory

__all__ = ["STATUSES", "ReferenceSource", "Simulator", "StopSimulation", "Trajectory"]
