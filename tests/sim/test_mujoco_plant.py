"""MuJoCo as the plant (wmm.sim.mujoco_plant): the same URDF on a floor, wheels that roll by
friction, against wmm's reduced model. Skipped, with the reason, without the optional
mujoco package (``pip install "wmm[mujoco]"``; the ``test`` extra installs it)."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from helpers import assert_close

from wmm.control import ZeroTorqueController
from wmm.errors import ConfigurationError, SimulationError
from wmm.params import MujocoParams, SimParams
from wmm.sim import Simulator

REASON = 'MuJoCo is an optional extra: pip install "wmm[mujoco]"'

#: Open-loop start: the arm out to the left, links 2 and 3 below the horizontal, where a
#: constant holding torque keeps it (a raised arm under a constant torque falls over, and
#: then the two plants differ by where it hits the floor, not by the wheels).
Q_OPEN = np.array([0.0, 0.0, 0.3, np.pi / 2, -0.4, 0.2])
T_OPEN = 2.0  # [s]
DT = 1e-3  # [s] the simulator's step


@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip("mujoco", reason=REASON)


def _plant(robot, **kwargs):
    from wmm.sim.mujoco_plant import MujocoPlant

    return MujocoPlant(robot, MujocoParams(**kwargs))


def _wheel_torque(t: float, kind: str) -> np.ndarray:
    """[N m] the open-loop wheel torques: a slalom (3 +- 2 sin(pi t)), straight, or a turn."""
    if kind == "slalom":
        return np.array([3.0 + 2.0 * np.sin(np.pi * t), 3.0 - 2.0 * np.sin(np.pi * t)])
    if kind == "straight":
        return np.array([3.0, 3.0])
    return np.array([2.0, -2.0])  # turn on the spot


def _open_loop(robot, kind: str, duration: float = T_OPEN, **params):
    """The same torque sequence (the arm's holding torque at the start, plus the wheels')
    given to the reduced model (RK4) and to MuJoCo; (N, nq + 2 + nv) states of both."""
    sim = Simulator(robot, ZeroTorqueController(robot), SimParams(dt=DT))
    plant = _plant(robot, **params)
    hold = robot.gravity(Q_OPEN)
    y_red = np.concatenate([Q_OPEN, np.zeros(2), np.zeros(robot.nv)])
    y_mj = plant.start(y_red, DT)
    red, mj = [y_red], [y_mj]
    for k in range(round(duration / DT)):
        tau = hold.copy()
        tau[:2] += _wheel_torque(k * DT, kind)
        y_red = sim.step(y_red, tau)
        y_mj = plant.step(y_mj, tau)
        red.append(y_red)
        mj.append(y_mj)
    return np.array(red), np.array(mj), plant


@pytest.fixture(scope="module")
def slalom(mujoco, paper_robot):
    return _open_loop(paper_robot, "slalom", wheel_contact="point")


def test_open_loop_point_wheels_follow_the_reduced_model(slalom):
    """2 s of the same torques: with a point contact under each wheel (the thin wheel of
    Eqs. 5-6) MuJoCo's platform stays within 1 cm and 15 mrad of the reduced model's over
    1.66 m of a slalom (measured: 2.8 mm, 4.3 mrad; arm 10 mrad, wheel rates 0.09 rad/s):
    the rolling constraint holds in MuJoCo to its soft contacts' creep."""
    red, mj, plant = slalom
    travelled = np.linalg.norm(red[-1, :2] - red[0, :2])
    assert travelled > 1.5 and abs(red[-1, 2] - red[0, 2]) > 0.3  # it went somewhere, turning
    assert np.linalg.norm(mj[:, :2] - red[:, :2], axis=1).max() < 0.01
    assert np.abs(mj[:, 2] - red[:, 2]).max() < 0.015
    assert np.abs(mj[:, 3:6] - red[:, 3:6]).max() < 0.03
    assert np.abs(mj[:, 8:10] - red[:, 8:10]).max() < 0.3  # wheel rates [rad/s]
    slip = plant.slip
    assert len(slip.t) == len(red) and slip.t[-1] == pytest.approx(T_OPEN)
    assert np.abs(slip.lateral).max() < 0.02  # [m/s] measured 5.2 mm/s
    assert np.abs(slip.yaw_rate_gap).max() < 0.02  # [rad/s] measured 5.2 mrad/s
    assert slip.tilt.max() < 5e-3 and slip.height.min() > -2e-3  # upright, on the floor


def test_open_loop_urdf_wheels_roll_straight_and_scrub_in_turns(mujoco, paper_robot):
    """With the URDF's 5 cm wide wheel cylinders MuJoCo touches the floor at both ends of
    each wheel's contact line: straight ahead that changes nothing (within 1 cm of the
    reduced model after 1 s), but turning scrubs the two contacts against each other, and
    a turn on the spot under +-2 N m makes 0.6 of the reduced model's heading change (the
    point contact makes all of it)."""
    red, mj, _ = _open_loop(paper_robot, "straight", duration=1.0)
    assert np.linalg.norm(red[-1, :2] - red[0, :2]) > 0.3
    assert np.linalg.norm(mj[:, :2] - red[:, :2], axis=1).max() < 0.01
    turned = {}
    for contact in ("urdf", "point"):
        red, mj, _ = _open_loop(paper_robot, "turn", duration=1.0, wheel_contact=contact)
        turned[contact] = (mj[-1, 2] - mj[0, 2]) / (red[-1, 2] - red[0, 2])
    assert turned["urdf"] < 0.8 and turned["point"] == pytest.approx(1.0, abs=0.05)


@pytest.mark.parametrize("which", ["paper", "tiago"])
def test_state_read_back_is_the_state_set(mujoco, which, paper_robot, tiago, rng):
    """start() places MuJoCo's robot at the reduced state and reads it back: pose, P_c (an
    offset point for TIAGo), wheel signs, arm, velocities; MuJoCo's end-effector is where
    Pinocchio puts it (the two parsers read the same kinematics from the URDF)."""
    robot = paper_robot if which == "paper" else tiago
    plant = _plant(robot)
    for _ in range(5):
        q = robot.random_configuration(rng)
        q[2] += 2 * np.pi * rng.integers(-2, 3)  # an unwrapped heading stays unwrapped
        y0 = np.concatenate([q, rng.uniform(-3, 3, 2), rng.normal(size=robot.nv)])
        y = plant.start(y0, DT)
        assert_close(y, y0, atol=1e-9, what=f"{which} state read back")
        assert plant.slip.ee_gap[0] < 1e-9
        assert abs(plant.slip.lateral[0]) < 1e-9  # the start velocity is a rolling one
        assert abs(plant.slip.speed_gap[0]) < 1e-9 and abs(plant.slip.yaw_rate_gap[0]) < 1e-9


def test_tiago_loads_with_its_meshes_and_two_inertias_replaced(mujoco, tiago):
    import pinocchio as pin

    plant = _plant(tiago)
    assert set(plant.urdf.repaired) == {"base_antenna_left_link", "base_antenna_right_link"}
    assert plant.urdf.converted and all(p.endswith(".dae") for p in plant.urdf.converted)
    assert plant.model.body_mass.sum() == pytest.approx(pin.computeTotalMass(tiago.model))
    assert plant.model.nv == 6 + tiago.nv  # free base, wheels, torso, arm, head


def test_a_caster_with_friction_drags(mujoco, paper_robot):
    """Why the caster is frictionless: with the floor's friction on it (an engine's default
    mu = 1) the same 1 s of 3 N m per wheel moves the robot a tenth as far, or less."""
    _, mj, plant = _open_loop(paper_robot, "straight", duration=1.0)
    free = np.linalg.norm(mj[-1, :2] - mj[0, :2])
    m = plant.model
    caster = [
        g
        for g in range(m.ngeom)
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE and m.geom_priority[g] == 0
    ]
    caster = [g for g in caster if m.geom_bodyid[g] == plant._ix.root_body]
    assert len(caster) == 1
    m.geom_condim[caster[0]] = 3
    m.geom_friction[caster[0]] = [1.0, 0.005, 0.0001]
    y = plant.start(np.concatenate([Q_OPEN, np.zeros(2 + paper_robot.nv)]), DT)
    hold = paper_robot.gravity(Q_OPEN)
    for _k in range(1000):
        y = plant.step(y, hold + np.r_[3.0, 3.0, 0.0, 0.0, 0.0])
    dragged = np.linalg.norm(y[:2] - Q_OPEN[:2])
    assert free > 0.3 and dragged < 0.1 * free  # measured: 0.41 m and 1.7 mm


def _tracking(robot, duration: float, **params):
    """The circle-and-line tracking run of tests/sim/test_sim.py (0.1 m start error), on MuJoCo."""
    from test_sim import OFFSET, Q_PAPER, Offset, _circle_line

    plant = _plant(robot, **params)
    sim = Simulator(robot, params=SimParams(duration=duration), plant=plant)
    tr = sim.run(Offset(_circle_line(robot, Q_PAPER), OFFSET), Q_PAPER)
    assert tr.status == "completed", tr.reason
    assert sim.plant is plant and plant.slip.t[-1] == pytest.approx(duration)
    return tr


def test_closed_loop_tracking_on_mujoco(mujoco, paper_robot):
    """The computed-torque controller, unchanged, on MuJoCo's robot tracks to 1 mm after 3 s
    (measured 0.24 mm; the reduced model: 0.066 mm after 5 s)."""
    tr = _tracking(paper_robot, 5.0)
    err = np.linalg.norm(tr.e, axis=1)
    assert err[0] == pytest.approx(0.1, rel=1e-9)
    assert err[tr.t >= 3.0].max() < 1e-3


@pytest.mark.slow
def test_closed_loop_tracking_with_the_urdf_wheel_cylinders(mujoco, paper_robot):
    """With the URDF's wheel cylinders the scrub in turns is a disturbance the controller's
    model lacks: 2 mm after 5 s (measured 1.14 mm)."""
    tr = _tracking(paper_robot, 8.0, wheel_contact="urdf")
    assert np.linalg.norm(tr.e, axis=1)[tr.t >= 5.0].max() < 2e-3


def test_simulator_takes_the_plant_by_name(mujoco, paper_robot):
    from wmm.sim.mujoco_plant import MujocoPlant

    assert isinstance(Simulator(paper_robot, plant="mujoco").plant, MujocoPlant)
    assert isinstance(Simulator(paper_robot, params=SimParams(plant="mujoco")).plant, MujocoPlant)
    assert Simulator(paper_robot).plant is None  # the reduced model
    with pytest.raises(ConfigurationError, match="unknown plant 'gazebo'; plants are: reduced"):
        Simulator(paper_robot, plant="gazebo")


def test_runs_are_deterministic(mujoco, paper_robot):
    a = _open_loop(paper_robot, "slalom", duration=0.3)[1]
    b = _open_loop(paper_robot, "slalom", duration=0.3)[1]
    assert np.array_equal(a, b)


def test_bad_plant_settings_are_refused(mujoco, paper_robot):
    plant = _plant(paper_robot, timestep=3e-4)
    with pytest.raises(SimulationError, match=r"timestep \(0.0003 s\) must divide"):
        plant.start(np.zeros(paper_robot.nq + 2 + paper_robot.nv), DT)
    with pytest.raises(ConfigurationError, match="MujocoParams.wheel_contact must be"):
        MujocoParams(wheel_contact="wide")
    with pytest.raises(ConfigurationError, match="MujocoParams.integrator must be one of"):
        MujocoParams(integrator="verlet")


def test_a_tipped_platform_ends_the_run_as_diverged(mujoco, paper_robot):
    """A platform tilted past max_tilt stops the run with the reason; here a 1 urad bound
    that the robot's own settling on the soft floor exceeds."""
    plant = _plant(paper_robot, max_tilt=1e-6)
    sim = Simulator(paper_robot, params=SimParams(duration=1.0), plant=plant)
    from wmm.control import ConstantReference

    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    tr = sim.run(ConstantReference(paper_robot.task_position(q0)), q0)
    assert tr.status == "diverged"
    assert "tipped over in MuJoCo" in tr.reason and "max_tilt = 1e-06 rad" in tr.reason


def test_without_mujoco_the_plant_says_how_to_install_it(monkeypatch, paper_robot):
    """Runs without mujoco too: the default plant needs nothing, the MuJoCo plant names the
    extra that installs it."""
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    from wmm.sim.mujoco_plant import MujocoPlant, mujoco_available

    assert not mujoco_available()
    with pytest.raises(ConfigurationError, match=r'pip install "wmm\[mujoco\]"'):
        MujocoPlant(paper_robot)
    assert Simulator(paper_robot).plant is None


@pytest.mark.slow
@pytest.mark.parametrize("name", ["cluttered", "tiago"])
def test_shipped_scenarios_on_mujoco(mujoco, name):
    """The cluttered and TIAGo scenarios with simulation.plant = mujoco: the goal, 1 cm of
    tracking after the start transient, no collision, little slip once the start error is
    taken up (docs/reproduction.md; the paper's scenario is scenarios/imece2014-mujoco.yaml,
    run by tests/scenario/test_scenarios.py)."""
    import dataclasses

    from conftest import REPO

    from wmm.scenario import load_scenario, run_scenario

    sc = load_scenario(REPO / "scenarios" / f"{name}.yaml")
    sc = dataclasses.replace(sc, simulation=dataclasses.replace(sc.simulation, plant="mujoco"))
    s = run_scenario(sc).summary.to_json()
    assert s["success"] and s["goal_reached"] and s["collisions"] == 0, s["reason"]
    assert s["max_tracking_error_after_transient_m"] <= 0.01
    p = s["plant"]
    assert p["max_lateral_slip_after_transient_m_s"] < 0.01
    assert p["max_tilt_rad"] < 0.01
