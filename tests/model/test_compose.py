"""wmm.model.compose: an arm of example-robot-data mounted on the paper's platform."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import wmm
from wmm.errors import ModelError
from wmm.model.compose import compose
from wmm.resources import resolve_robot_path

UR5 = "example-robot-data:ur_description/urdf/ur5_robot.urdf"
MOUNT_XYZ, MOUNT_RPY = (0.1, -0.02, 0.25), (0.0, 0.0, 0.3)


@pytest.fixture(scope="module")
def ur5_on_paper(tmp_path_factory, repo):
    out = tmp_path_factory.mktemp("compose") / "ur5_on_wmm.urdf"
    compose(
        repo / "urdf" / "wmm.urdf",
        UR5,
        out,
        parent_link="base_link",
        xyz=MOUNT_XYZ,
        rpy=MOUNT_RPY,
        drop=("link_1",),
        prefix="ur5_",
    )
    return out


def test_composed_robot_loads_as_a_mobile_manipulator(ur5_on_paper):
    robot = wmm.Robot.from_urdf(ur5_on_paper, ee_frame="ur5_tool0")
    assert robot.n_arm == 6  # the paper's three arm joints are gone, the UR5's six are there
    assert all(n.startswith("ur5_") for n in robot.arm_joint_names)
    assert robot.drive.right_joint == "wheel_right_joint"
    assert robot.offset == pytest.approx(0.2)


def test_end_effector_is_the_mount_times_the_arm_alone(ur5_on_paper, rng):
    """The composed robot's tool position equals the mount's pose times the UR5's own
    forward kinematics, computed by Pinocchio on the UR5's URDF alone."""
    robot = wmm.Robot.from_urdf(ur5_on_paper, ee_frame="ur5_tool0")
    arm = pin.buildModelFromUrdf(str(resolve_robot_path(UR5)))
    data = arm.createData()
    tool = arm.getFrameId("tool0")
    mount = pin.SE3(pin.rpy.rpyToMatrix(*MOUNT_RPY), np.array(MOUNT_XYZ))
    for _ in range(10):
        joints = rng.uniform(robot.arm_lower, robot.arm_upper)
        q = np.concatenate([[0.0, 0.0, 0.0], joints])  # base_link at the origin (P_c there)
        qa = pin.neutral(arm)
        for name, value in zip(robot.arm_joint_names, joints, strict=True):
            qa[arm.joints[arm.getJointId(name.removeprefix("ur5_"))].idx_q] = value
        pin.framesForwardKinematics(arm, data, qa)
        expected = (mount * data.oMf[tool]).translation
        np.testing.assert_allclose(robot.ee_position(q), expected, atol=1e-12)


def test_bad_names_are_refused(tmp_path, repo):
    base = repo / "urdf" / "wmm.urdf"
    with pytest.raises(ModelError, match="no link 'nowhere' to mount"):
        compose(base, UR5, tmp_path / "x.urdf", parent_link="nowhere")
    with pytest.raises(ModelError, match="no link 'arm' to drop"):
        compose(base, UR5, tmp_path / "x.urdf", parent_link="base_link", drop=("arm",))
    with pytest.raises(ModelError, match="clashes"):
        compose(base, base, tmp_path / "x.urdf", parent_link="base_link", prefix="")
    assert not (tmp_path / "x.urdf").exists()
