"""The control layer: task-space computed-torque control, Eqs. (21)-(24)."""

from .computed_torque import (
    ComputedTorqueController,
    ControlOutput,
    TaskReference,
    ZeroTorqueController,
)
from .gains import TASK_DIM, TaskGains
from .references import (
    CircleLineReference,
    ConstantReference,
    FunctionReference,
    LinearReference,
    time_warp,
)

__all__ = [
    "TASK_DIM",
    "CircleLineReference",
    "ComputedTorqueController",
    "ConstantReference",
    "ControlOutput",
    "FunctionReference",
    "LinearReference",
    "TaskGains",
    "TaskReference",
    "ZeroTorqueController",
    "time_warp",
]
