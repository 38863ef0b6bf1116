"""The redundancy-resolution layer: a multi-objective GA (pymoo NSGA-II), Section 3 items I-IV."""

from .problem import ClearanceFn, PlacementProblem, PlacementRepair, wrap_angle
from .solver import RedundancyResolver, RedundancyResult

__all__ = [
    "ClearanceFn",
    "PlacementProblem",
    "PlacementRepair",
    "RedundancyResolver",
    "RedundancyResult",
    "wrap_angle",
]
