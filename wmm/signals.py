"""Control-flow signals shared by layers that must not import each other.

:class:`StopSimulation` is raised by a reference source (the planner) or a
callback to end a simulation early; the simulator catches it. It lives here, below
both, so that the planning layer does not import the simulation layer.
"""

from __future__ import annotations

__all__ = ["StopSimulation"]


class StopSimulation(Exception):
    """Raised by a reference source or callback to end a run early.

    Args:
        reason: why (goes to :attr:`wmm.sim.Trajectory.reason`).
        diverged: True if the run failed (status ``diverged``), False for a
            normal end (status ``stopped``).
    """

    def __init__(self, reason: str, diverged: bool = False) -> None:
        super().__init__(reason)
        self.reason = reason
        self.diverged = diverged
