"""Task Jacobian, velocity map and Eq. (5): finite differences and the paper's closed forms."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import assert_close, fd_derivative

from wmm.errors import ConfigurationError
from wmm.model import manipulability

N_CONFIGS = 100


def test_task_jacobian_matches_fd_along_pinocchio_velocity(any_robot, rng):
    """J v equals d/dt X when Pinocchio's configuration moves with velocity H_l v."""
    robot = any_robot
    model, data = robot.model, robot.model.createData()

    def task_from_full(qf):
        pin.framesForwardKinematics(model, data, qf)
        return np.concatenate(
            [
                data.oMf[robot.ee_frame_id].translation,
                data.oMf[robot.platform_frame_id].translation[:2],
            ]
        )

    worst = 0.0
    for _ in range(N_CONFIGS):
        q = robot.random_configuration(rng)
        v = rng.normal(size=robot.nv)
        qf = robot.full_configuration(q)
        vf = robot.full_velocity(v)
        fd = fd_derivative(lambda eps: task_from_full(pin.integrate(model, qf, eps * vf)), h=1e-3)
        J = robot.task_jacobian(q)
        assert_close(J @ v, fd, atol=1e-6, what="J v vs FD along H_l v")
        worst = max(worst, float(np.max(np.abs(J @ v - fd))))
    assert worst < 1e-6


def test_task_jacobian_matches_fd_along_velocity_map(any_robot, rng):
    """J v equals d/dt X(q) with q_dot = H(q) v in the paper's world coordinates (Eq. 6)."""
    robot = any_robot
    for _ in range(N_CONFIGS):
        q = robot.random_configuration(rng)
        v = rng.normal(size=robot.nv)
        qd = robot.velocity_map(q) @ v
        fd = fd_derivative(lambda eps: robot.task_position(q + eps * qd), h=1e-3)
        assert_close(robot.task_jacobian(q) @ v, fd, atol=1e-6, what="J v vs FD along H(q) v")


def test_drift_matches_fd_of_jacobian(any_robot, rng):
    """J_dot v (classical acceleration at v_dot = 0) equals d/dt (J(q(t)) v)."""
    robot = any_robot
    for _ in range(30):
        q = robot.random_configuration(rng)
        v = rng.normal(size=robot.nv)
        qd = robot.velocity_map(q) @ v
        J, drift = robot.task_jacobian_and_drift(q, v)
        assert_close(J, robot.task_jacobian(q), atol=1e-14)
        fd = fd_derivative(lambda eps: robot.task_jacobian(q + eps * qd) @ v, h=1e-3)
        assert_close(drift, fd, atol=1e-6, what="J_dot v")


def appendix_i(q, R=0.1, b=0.3, d=0.2, l2=0.5, l3=0.5):
    """Appendix I with J21 and J22 corrected (ERRATA item 2)."""
    _, _, phi, t1, t2, t3 = q
    k = R / (2 * b)
    s, c = np.sin(phi), np.cos(phi)
    sp, cp = np.sin(phi + t1), np.cos(phi + t1)
    A1 = l2 * np.cos(t2) * sp + l3 * np.cos(t2 + t3) * sp
    A2 = l2 * np.sin(t2) * cp + l3 * np.sin(t2 + t3) * cp
    B1 = l2 * np.cos(t2) * cp + l3 * np.cos(t2 + t3) * cp
    B2 = l2 * np.sin(t2) * sp + l3 * np.sin(t2 + t3) * sp
    return np.array(
        [
            [
                k * (b * c - d * s) - k * A1,
                k * (b * c + d * s) + k * A1,
                -A1,
                -A2,
                -l3 * np.sin(t2 + t3) * cp,
            ],
            [
                k * (b * s + d * c) + k * B1,
                k * (b * s - d * c) - k * B1,
                B1,
                -B2,
                -l3 * np.sin(t2 + t3) * sp,
            ],
            [0, 0, 0, l2 * np.cos(t2) + l3 * np.cos(t2 + t3), l3 * np.cos(t2 + t3)],
            [k * (b * c - d * s), k * (b * c + d * s), 0, 0, 0],
            [k * (b * s + d * c), k * (b * s - d * c), 0, 0, 0],
        ]
    )


def det_closed_form(q, R=0.1, b=0.3, d=0.2, l2=0.5, l3=0.5):
    """ERRATA item 3: det J = (R^2 d / 2b) l2 l3 sin th3 (l2 cos th2 + l3 cos(th2 + th3))."""
    t2, t3 = q[4], q[5]
    return R**2 * d / (2 * b) * l2 * l3 * np.sin(t3) * (l2 * np.cos(t2) + l3 * np.cos(t2 + t3))


def test_paper_jacobian_is_appendix_i_and_det_is_closed_form(paper_robot, rng):
    for _ in range(N_CONFIGS):
        q = paper_robot.random_configuration(rng)
        J = paper_robot.task_jacobian(q)
        assert_close(J, appendix_i(q), atol=1e-12, what="Appendix I (J21/J22 fixed)")
        assert np.linalg.det(J) == pytest.approx(det_closed_form(q), abs=1e-15)


def test_printed_j21_is_wrong(paper_robot):
    """The printed J21 = R/2b (b sin phi + d sin phi) + ... does not match: the fix is needed."""
    q = np.array([0.0, 0.0, 0.0, 0.3, 0.2, 0.4])  # phi = 0: printed J21 lacks the d cos(phi) term
    J = paper_robot.task_jacobian(q)
    k, d = 0.1 / 0.6, 0.2
    assert abs(J[1, 0] - appendix_i(q)[1, 0]) < 1e-12
    assert abs(J[1, 0] - (appendix_i(q)[1, 0] - k * d)) > 0.03


@pytest.mark.parametrize(
    "arm",
    [
        (0.3, 0.4, 0.0),  # th3 = 0: stretched
        (1.0, -0.5, np.pi),  # th3 = pi: folded
        (0.2, np.pi / 3, np.pi / 3),  # l2 cos th2 + l3 cos(th2 + th3) = 0: wrist on joint-1 axis
        # The paper's start (ERRATA item 5): end-effector at (x_c, y_c, 0.4), so r = 0 and
        # sin th2 + sin(th2 + th3) = -0.2: th2 = -asin 0.1, th3 = -pi + 2 asin 0.1.
        (0.0, -np.arcsin(0.1), -np.pi + 2 * np.arcsin(0.1)),
    ],
)
def test_singular_set(paper_robot, arm):
    q = np.array([-2.2, -4.5, 0.0, *arm])
    if arm[0] == 0.0:
        assert_close(
            paper_robot.ee_position(q), [-2.2, -4.5, 0.4], atol=1e-12, what="paper's start"
        )
    J = paper_robot.task_jacobian(q)
    assert abs(np.linalg.det(J)) < 1e-15
    assert manipulability(J) < 1e-12
    assert manipulability(paper_robot.arm_position_jacobian(q)) < 1e-12


def test_regular_configuration_is_not_singular(paper_robot):
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    assert abs(np.linalg.det(paper_robot.task_jacobian(q))) > 1e-4


def test_velocity_map_satisfies_eq5(any_robot, rng):
    robot = any_robot
    worst = 0.0
    for _ in range(N_CONFIGS):
        q = robot.random_configuration(rng)
        v = rng.normal(size=robot.nv)
        worst = max(worst, abs(robot.constraint_residual(q, robot.velocity_map(q) @ v)))
    assert worst < 1e-15


def test_pinocchio_platform_velocity_satisfies_eq5(any_robot, rng):
    """The velocity of P_c that Pinocchio computes from H_l v has no lateral slip term."""
    robot = any_robot
    model, data = robot.model, robot.model.createData()
    for _ in range(N_CONFIGS):
        q = robot.random_configuration(rng)
        v = rng.normal(size=robot.nv)
        qf, vf = robot.full_configuration(q), robot.full_velocity(v)
        pin.forwardKinematics(model, data, qf, vf)
        pin.updateFramePlacements(model, data)
        vel = pin.getFrameVelocity(model, data, robot.platform_frame_id, pin.LOCAL_WORLD_ALIGNED)
        xd, yd, phid = vel.linear[0], vel.linear[1], vel.angular[2]
        assert abs(xd * np.sin(q[2]) - yd * np.cos(q[2]) + robot.offset * phid) < 1e-13
        assert_close([xd, yd, phid], robot.velocity_map(q)[:3] @ v, atol=1e-13, what="Eq. (6)")


def test_axle_centre_does_not_slip(any_robot, rng):
    """Rolling without slip: the wheel contact points have zero velocity."""
    robot = any_robot
    model, data = robot.model, robot.model.createData()
    R = robot.wheel_radius
    for _ in range(20):
        q = robot.random_configuration(rng)
        v = rng.normal(size=robot.nv)
        qf, vf = robot.full_configuration(q), robot.full_velocity(v)
        pin.forwardKinematics(model, data, qf, vf)
        for name in (robot.drive.right_joint, robot.drive.left_joint):
            j = model.getJointId(name)
            oMi = data.oMi[j]
            contact = oMi.translation - np.array(
                [0.0, 0.0, R]
            )  # wheel centre at height R above ground
            vel = data.v[j]  # in the wheel joint frame
            world_v = oMi.rotation @ vel.linear + np.cross(
                oMi.rotation @ vel.angular, contact - oMi.translation
            )
            assert_close(world_v, np.zeros(3), atol=1e-12, what=f"{name} contact velocity")


def test_ee_configuration_jacobian_matches_fd(any_robot, rng):
    robot = any_robot
    for _ in range(30):
        q = robot.random_configuration(rng)
        dq = rng.normal(size=robot.nq)
        fd = fd_derivative(lambda eps: robot.ee_position(q + eps * dq), h=1e-3)
        assert_close(robot.ee_configuration_jacobian(q) @ dq, fd, atol=1e-7, what="dp_e/dq")


def test_configuration_inertia(any_robot, rng):
    """1/2 dq^T M_q dq is the kinetic energy of the free-coordinate motion dq (wheels still)."""
    robot = any_robot
    model, data = robot.model, robot.model.createData()
    total = pin.computeTotalMass(model)
    for _ in range(10):
        q = robot.random_configuration(rng)
        Mq = robot.configuration_inertia(q)
        assert_close(Mq, Mq.T, atol=1e-12)
        assert Mq[0, 0] == pytest.approx(total) and Mq[1, 1] == pytest.approx(total)
        dq = rng.normal(size=robot.nq)
        # The same motion by finite differences of Pinocchio's configuration.
        qf0 = robot.full_configuration(q)
        h = 1e-6
        vf = pin.difference(
            model, robot.full_configuration(q - h * dq), robot.full_configuration(q + h * dq)
        ) / (2 * h)
        assert 0.5 * dq @ Mq @ dq == pytest.approx(
            pin.computeKineticEnergy(model, data, qf0, vf), rel=1e-6
        )


def test_index_map_places_q_and_v_in_pinocchio(any_robot, rng):
    """robot.indices: the arm and wheel entries of Pinocchio's q and v are where it says,
    and its arrays are read-only."""
    robot = any_robot
    idx = robot.indices
    model = robot.model
    assert model.joints[idx.root_joint].shortname() == "JointModelPlanar"
    assert idx.root_idx_q == model.joints[idx.root_joint].idx_q
    assert [model.names[j] for j in idx.wheel_joints] == [
        robot.drive.right_joint,
        robot.drive.left_joint,
    ]
    assert tuple(model.names[j] for j in idx.arm_joints) == robot.arm_joint_names
    for a in (idx.arm_idx_q, idx.arm_idx_v, idx.arm_continuous):
        assert not a.flags.writeable
    q = robot.random_configuration(rng)
    w = rng.uniform(-np.pi, np.pi, size=2)
    qf = robot.full_configuration(q, w)
    out = np.empty(model.nq)
    assert robot.full_configuration_unchecked(q, w, out) is out
    assert np.array_equal(out, qf)
    arm = q[3:]
    cont = idx.arm_continuous
    assert_close(qf[idx.arm_idx_q[~cont]], arm[~cont], atol=0.0)
    assert_close(qf[idx.arm_idx_q[cont] + 1], np.sin(arm[cont]), atol=1e-15)
    signs = (robot.drive.right_sign, robot.drive.left_sign)
    for k in range(2):
        iq = idx.wheel_idx_q[k]
        assert_close(np.arctan2(qf[iq + 1], qf[iq]), signs[k] * w[k], atol=1e-12)
    # The velocity map moves the arm rates to arm_idx_v and the wheel rates to wheel_idx_v.
    H = robot.local_velocity_map
    assert_close(H[idx.arm_idx_v, 2:], np.eye(robot.n_arm), atol=0.0)
    assert_close(H[list(idx.wheel_idx_v), :2], np.diag(signs), atol=0.0)


def test_eq6_one_definition(any_robot, rng):
    """platform_rates (floats) and platform_matrix (its matrix) are Eq. (6) and satisfy Eq. (5)."""
    drive = any_robot.drive
    for _ in range(20):
        phi, wr, wl = rng.uniform(-np.pi, np.pi), rng.normal(), rng.normal()
        rates = np.array(drive.platform_rates(phi, wr, wl))
        assert_close(drive.platform_matrix(phi) @ [wr, wl], rates, atol=1e-14)
        assert abs(drive.constraint_residual(phi, *rates)) < 1e-14
        # Closed form of Eq. (6) (docs/model.md).
        r, b, d = drive.wheel_radius, drive.half_track, drive.offset
        S = (r / (2 * b)) * np.array(
            [
                [b * np.cos(phi) - d * np.sin(phi), b * np.cos(phi) + d * np.sin(phi)],
                [b * np.sin(phi) + d * np.cos(phi), b * np.sin(phi) - d * np.cos(phi)],
                [1.0, -1.0],
            ]
        )
        assert_close(S @ [wr, wl], rates, atol=1e-14)


def test_one_pass_and_unchecked_kinematics_are_the_checked_calls_bit_for_bit(any_robot, rng):
    """``task_position_and_jacobian`` (one kinematics pass, the joint-limit guard's) and the
    ``_unchecked`` variants give the numbers of the calls they stand for, to the last bit."""
    for _ in range(200):
        q = any_robot.random_configuration(rng, platform_box=3.0)
        X, J = any_robot.task_position_and_jacobian(q)
        np.testing.assert_array_equal(X, any_robot.task_position(q))
        np.testing.assert_array_equal(J, any_robot.task_jacobian(q))
        np.testing.assert_array_equal(
            any_robot.arm_position_jacobian_unchecked(q), any_robot.arm_position_jacobian(q)
        )
        np.testing.assert_array_equal(
            any_robot.velocity_map_unchecked(q), any_robot.velocity_map(q)
        )
    with pytest.raises(ConfigurationError, match="non-finite"):
        any_robot.task_position_and_jacobian(np.full(any_robot.nq, np.nan))
