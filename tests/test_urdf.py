"""urdf/wmm.urdf is the paper's robot: Tables 1-2 and Eq. (7), read back from the model."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from helpers import assert_close

import wmm

L1 = L2 = L3 = 0.5  # [m] Table 1
LINK_MASS = 0.6  # [kg]
LINK_COM = 0.25  # [m]
I_LONG, I_TRANS = 0.0013, 0.04  # [kg m^2] Table 1: Izz (along the link), Ixx = Iyy


def test_yourdfpy_loads_and_validates(repo):
    urdf = yourdfpy.URDF.load(
        str(repo / "urdf" / "wmm.urdf"), build_scene_graph=False, load_meshes=False
    )
    assert urdf.validate()
    assert set(urdf.joint_map) >= {
        "joint_1",
        "joint_2",
        "joint_3",
        "wheel_right_joint",
        "wheel_left_joint",
    }


def test_every_body_has_visual_and_collision_geometry(paper_robot):
    for link in paper_robot.urdf.link_names:
        assert paper_robot.urdf.shapes(link, collision=True), f"{link} has no collision geometry"
        assert paper_robot.urdf.shapes(link, collision=False), f"{link} has no visual geometry"


def test_tables_1_and_2_read_back(paper_robot):
    model = paper_robot.model
    # Table 2: R, b, d read from the URDF's wheel joints and collision radius.
    assert paper_robot.wheel_radius == pytest.approx(0.1, abs=1e-12)
    assert paper_robot.half_track == pytest.approx(0.3, abs=1e-12)
    assert paper_robot.offset == pytest.approx(0.2, abs=1e-12)
    # Platform body: 70 kg, Iz = 6.12 kg m^2 about P_c, centre of mass at P_c.
    platform = model.inertias[1]
    assert platform.mass == pytest.approx(70.0, abs=1e-12)
    assert platform.inertia[2, 2] == pytest.approx(6.12, abs=1e-12)
    assert_close(platform.lever, np.zeros(3), atol=1e-12, what="platform centre of mass")
    # Table 1: links.
    for name, long_axis in (("joint_1", 2), ("joint_2", 0), ("joint_3", 0)):
        link = model.inertias[model.getJointId(name)]
        assert link.mass == pytest.approx(LINK_MASS, abs=1e-12)
        com = np.zeros(3)
        com[long_axis] = LINK_COM
        assert_close(link.lever, com, atol=1e-12, what=f"{name} centre of mass")
        expected = np.full(3, I_TRANS)
        expected[long_axis] = I_LONG
        assert_close(
            np.diag(link.inertia), expected, atol=1e-12, what=f"{name} inertia about its com"
        )
    # Link lengths: joint 2 sits l1 above joint 1, joint 3 l2 along link 2, ee l3 along link 3.
    assert_close(
        model.jointPlacements[model.getJointId("joint_2")].translation, [0, 0, L1], atol=1e-12
    )
    assert_close(
        model.jointPlacements[model.getJointId("joint_3")].translation, [L2, 0, 0], atol=1e-12
    )
    assert_close(
        model.frames[paper_robot.ee_frame_id].placement.translation, [L3, 0, 0], atol=1e-12
    )
    # Arm joint 1 is at P_c, ground level.
    assert_close(
        model.jointPlacements[model.getJointId("joint_1")].translation, np.zeros(3), atol=1e-12
    )


def test_wheel_choices(paper_robot):
    model = paper_robot.model
    for name in ("wheel_right_joint", "wheel_left_joint"):
        wheel = model.inertias[model.getJointId(name)]
        assert wheel.mass == pytest.approx(1.0)
        # Solid disc of R = 0.1 m, width 0.05 m: spin 1/2 m R^2, diametral m (3R^2 + w^2)/12.
        assert wheel.inertia[2, 2] == pytest.approx(0.5 * 0.1**2)
        assert wheel.inertia[0, 0] == pytest.approx((3 * 0.1**2 + 0.05**2) / 12, rel=1e-3)


def eq7(q):
    xc, yc, phi, t1, t2, t3 = q
    r = L2 * np.cos(t2) + L3 * np.cos(t2 + t3)
    return np.array(
        [
            xc + r * np.cos(phi + t1),
            yc + r * np.sin(phi + t1),
            L1 + L2 * np.sin(t2) + L3 * np.sin(t2 + t3),
        ]
    )


def test_forward_kinematics_is_eq7(paper_robot, rng):
    for _ in range(200):
        q = paper_robot.random_configuration(rng)
        assert_close(paper_robot.ee_position(q), eq7(q), atol=1e-12, what="Eq. (7)")
        assert_close(paper_robot.platform_point(q), q[:2], atol=1e-12, what="P_c")


def test_pinocchio_loads_with_planar_root(paper_robot):
    model = paper_robot.model
    assert isinstance(model.joints[1].extract(), pin.JointModelPlanar)
    assert model.joints[1].nq == 4 and model.joints[1].nv == 3
    assert paper_robot.nq == 6 and paper_robot.nv == 5
    assert paper_robot.arm_joint_names == ("joint_1", "joint_2", "joint_3")


def test_paper_robot_default_path_is_the_repository_urdf(repo):
    assert wmm.paper_urdf().resolve() == (repo / "urdf" / "wmm.urdf").resolve()
