"""``wmm bench``: performance figures as ratios measured in the same run.

Sections (each a module): ``model`` (task Jacobian and reduced dynamics against
the bare Pinocchio calls they make), ``control`` (one closed-loop step against
its bare Pinocchio calls, and the cost of a simulated second of a 10 s tracking
run with each integrator against 1000 such bare steps),
``collision`` (FCL distance queries against the obstacle count), ``planning``
(one planning step against the obstacle count), ``ga`` (one GA call cold and
warm-started, evaluations per second), ``reactive_qp`` (one update of the
reactive-QP baseline and one of its torque steps, against their bare calls),
``end-to-end`` (the paper's scenario as ``wmm run`` runs it, and by phase, against
its bare floor: simulated seconds x 1000 x the bare 1 kHz step).
Speed is never asserted in tests; compare the JSON of two runs instead.
"""

from __future__ import annotations

import os
import platform
from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from ..model import Robot
from .collision import bench_collision
from .control import bench_control
from .end_to_end import bench_end_to_end
from .model import bench_model
from .planning import bench_planning
from .reactive_qp import bench_reactive_qp
from .redundancy import bench_redundancy
from .timing import BenchResult, time_call, time_pair

__all__ = [
    "SECTIONS",
    "BenchResult",
    "default_robots",
    "machine_info",
    "run",
    "time_call",
    "time_pair",
]

#: Section name -> function(robot, quick) returning rows.
SECTIONS: dict[str, Callable[[Robot, bool], list[BenchResult]]] = {
    "model": lambda robot, quick: bench_model(
        robot, number=300 if quick else 2000, repeat=3 if quick else 7
    ),
    "control": bench_control,
    "collision": bench_collision,
    "planning": bench_planning,
    "ga": bench_redundancy,
    "reactive_qp": bench_reactive_qp,
    "end-to-end": bench_end_to_end,
}

TIAGO_URDF = "example-robot-data:tiago_description/robots/tiago_no_hand.urdf"


def default_robots() -> list[Robot]:
    """The paper's robot and TIAGo (example-robot-data)."""
    return [
        Robot.from_urdf(),
        Robot.from_urdf(
            TIAGO_URDF, wheels=("wheel_right_joint", "wheel_left_joint"), ee_frame="arm_tool_link"
        ),
    ]


def machine_info() -> dict:
    """Facts that make two runs comparable."""
    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
    }


def run(
    sections: Sequence[str] | None = None,
    quick: bool = False,
    robots: Sequence[Robot] | None = None,
) -> list[BenchResult]:
    """Run the named sections (all when ``None``) on ``robots`` (both by default)."""
    names = list(SECTIONS) if sections is None else list(sections)
    unknown = [n for n in names if n not in SECTIONS]
    if unknown:
        from ..errors import WmmError

        raise WmmError(
            f"unknown benchmark section(s) {unknown}; sections are: {', '.join(SECTIONS)}"
        )
    robots = list(robots) if robots is not None else default_robots()
    rows: list[BenchResult] = []
    for name in names:
        for robot in robots:
            rows.extend(SECTIONS[name](robot, quick))
    return rows
