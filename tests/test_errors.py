"""Bad input to the model layer raises a wmm error that names the problem and the alternatives."""

from __future__ import annotations

import numpy as np
import pytest

import wmm
from wmm.errors import ConfigurationError, ModelError


def test_wrong_length_q_names_the_convention(paper_robot):
    with pytest.raises(
        ConfigurationError, match=r"shape \(6,\) = \[x_c, y_c, phi, joint_1, joint_2, joint_3\]"
    ):
        paper_robot.ee_position(np.zeros(5))
    with pytest.raises(ConfigurationError, match=r"shape \(5,\) = \[w_r, w_l"):
        paper_robot.reduced_dynamics(np.zeros(6), np.zeros(6))
    with pytest.raises(ConfigurationError, match="non-finite"):
        paper_robot.task_jacobian(np.array([0, 0, np.nan, 0, 0, 0]))
    assert issubclass(ConfigurationError, wmm.WmmError)


def test_missing_urdf(tmp_path):
    with pytest.raises(ModelError, match="URDF file not found: .*nowhere.urdf"):
        wmm.Robot.from_urdf(tmp_path / "nowhere.urdf")


def test_missing_example_robot_data_file_lists_robots():
    with pytest.raises(
        ModelError, match="example-robot-data has these robots: .*tiago_description"
    ):
        wmm.Robot.from_urdf("example-robot-data:nobot_description/robots/x.urdf")


def test_not_xml(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="bad.urdf"):
        wmm.Robot.from_urdf(bad)


ONE_WHEEL = """<?xml version="1.0"?>
<robot name="unicycle">
  <link name="base"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="wheel"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <collision><geometry><cylinder radius="0.1" length="0.02"/></geometry></collision></link>
  <joint name="wheel_joint" type="continuous"><parent link="base"/><child link="wheel"/>
    <origin xyz="0 0 0.1" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="arm_joint" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def test_urdf_without_two_wheels(tmp_path):
    path = tmp_path / "unicycle.urdf"
    path.write_text(ONE_WHEEL)
    with pytest.raises(
        ModelError, match=r"expected two drive wheels .* found 1: 'wheel_joint'.*'arm_joint'"
    ):
        wmm.Robot.from_urdf(path)


def test_named_wheel_not_in_model(paper_robot):
    with pytest.raises(
        ModelError, match=r"wheel joint 'rear' not in the model; joints are: .*'joint_1'"
    ):
        wmm.Robot.from_urdf(paper_robot.urdf.path, wheels=("rear", "wheel_left_joint"))


def test_wheels_in_wrong_order(paper_robot):
    with pytest.raises(ModelError, match="right wheel 'wheel_left_joint' must be at smaller y"):
        wmm.Robot.from_urdf(paper_robot.urdf.path, wheels=("wheel_left_joint", "wheel_right_joint"))


def test_end_effector_frame_not_in_model(paper_robot):
    with pytest.raises(
        ModelError, match=r"end-effector frame 'hand' not found; the likeliest are 'ee_link'"
    ):
        wmm.Robot.from_urdf(paper_robot.urdf.path, ee_frame="hand")


def test_zero_lookahead_is_refused(paper_robot):
    with pytest.raises(ModelError, match="lookahead must be > 0.001 m"):
        wmm.Robot.from_urdf(paper_robot.urdf.path, lookahead=0.0)


def test_tiago_without_ee_frame_suggests_the_arm_tip():
    with pytest.raises(
        ModelError,
        match=r"no end-effector frame .* the likeliest are 'arm_tool_link', 'wrist_ft_tool_link', "
        r"'arm_7_link', 'wrist_ft_link', 'arm_6_link'",
    ):
        wmm.Robot.from_urdf("example-robot-data:tiago_description/robots/tiago_no_hand.urdf")
