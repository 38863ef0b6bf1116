"""Fixtures shared by the tests: the paper's robot and TIAGo, loaded once."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import wmm

REPO = Path(__file__).resolve().parent.parent
TIAGO = "example-robot-data:tiago_description/robots/tiago_no_hand.urdf"
TIAGO_EE = "arm_tool_link"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def paper_robot() -> wmm.Robot:
    return wmm.Robot.from_urdf(REPO / "urdf" / "wmm.urdf")


@pytest.fixture(scope="session")
def tiago() -> wmm.Robot:
    return wmm.Robot.from_urdf(
        TIAGO, wheels=("wheel_right_joint", "wheel_left_joint"), ee_frame=TIAGO_EE
    )


@pytest.fixture(params=["paper", "tiago"])
def any_robot(request, paper_robot, tiago) -> wmm.Robot:
    return paper_robot if request.param == "paper" else tiago


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20141114)


def pytest_collection_finish(session) -> None:
    """Start the shipped scenarios' runs in the background (tests/shipped.py) when a test
    that needs them was collected, so that they run beside the rest of the suite."""
    if session.config.option.collectonly:
        return
    if any(
        "runs" in getattr(item, "fixturenames", ())
        and item.module.__name__.endswith("test_scenarios")
        for item in session.items
    ):
        from shipped import RUNS

        RUNS.start_in_background()


def pytest_sessionfinish(session, exitstatus) -> None:
    """Kill the shipped runs that still go (an interrupted or failed session) and remove them."""
    if "shipped" in sys.modules:
        sys.modules["shipped"].RUNS.close()
