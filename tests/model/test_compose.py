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


# ----------------------------------------------------------------- what loading refuses
TIAGO_PRO = "example-robot-data:tiago_pro_description/robots/tiago_pro.urdf"


@pytest.mark.parametrize(
    "wheels", [None, ("wheel_front_right_joint", "wheel_front_left_joint")], ids=["found", "given"]
)
def test_a_four_wheel_base_is_not_a_differential_drive(wheels):
    """TIAGo Pro's mecanum base: refused even when two of its wheels are named (the other two
    would otherwise become arm joints)."""
    with pytest.raises(ModelError, match=r"the platform has 4 wheels .*not a differential drive"):
        wmm.Robot.from_urdf(TIAGO_PRO, wheels=wheels)


def test_end_effector_found_by_a_unique_suffix(tmp_path, repo):
    """A prefixed arm's tool frame is found by its unprefixed name, and without a name by
    the usual names' suffix (the Kinova's ``j2s6s200_end_effector``)."""
    kinova = compose(
        repo / "urdf" / "wmm.urdf",
        "example-robot-data:kinova_description/robots/kinova.urdf",
        tmp_path / "kinova_on_wmm.urdf",
        parent_link="base_link",
        xyz=(0.1, 0.0, 0.25),
        drop=("link_1",),
        prefix="kin_",
    )
    assert wmm.Robot.from_urdf(kinova).ee_frame == "kin_j2s6s200_end_effector"
    robot = wmm.Robot.from_urdf(kinova, ee_frame="j2s6s200_end_effector")
    assert robot.ee_frame == "kin_j2s6s200_end_effector"


def test_a_link_and_a_joint_of_one_name_is_the_link(tmp_path, repo):
    """A fixed joint named like its child link: the name is the link's frame, not an
    internal error from Pinocchio's lookup."""
    text = (repo / "urdf" / "wmm.urdf").read_text(encoding="utf-8")
    text = text.replace(
        '<joint name="ee_joint" type="fixed">', '<joint name="ee_link" type="fixed">'
    )
    path = tmp_path / "same_name.urdf"
    path.write_text(text, encoding="utf-8")
    robot = wmm.Robot.from_urdf(path, ee_frame="ee_link")
    frame = robot.model.frames[robot.ee_frame_id]
    assert frame.name == "ee_link" and frame.type == pin.BODY


def test_panda_candidates_rank_the_tcp_first_and_the_fingers_last(tmp_path, repo):
    panda = compose(
        repo / "urdf" / "wmm.urdf",
        "example-robot-data:panda_description/urdf/panda.urdf",
        tmp_path / "panda_on_wmm.urdf",
        parent_link="base_link",
        drop=("link_1",),
        prefix="p_",
    )
    with pytest.raises(ModelError, match=r"the likeliest are 'p_panda_hand_tcp'") as info:
        wmm.Robot.from_urdf(panda, ee_frame="flange")
    likeliest = str(info.value).split("the likeliest are ")[1].split(";")[0]
    assert "finger" not in likeliest.split(",")[0]
