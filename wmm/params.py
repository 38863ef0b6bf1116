"""Every tunable value the paper leaves open, in one place, with its unit and reason.

Each layer takes one of these frozen dataclasses; a scenario file overrides
fields by name (docs/scenarios.md). docs/parameters.md lists the same fields with
the reasons at more length; ``tests/test_parameters.py`` checks that every field
here is listed there. Construction validates and raises
:class:`~wmm.errors.ConfigurationError` naming the field, never ``assert``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .errors import ConfigurationError
from .validation import FieldError, Flag, choice, integer, real, validated_dataclass

__all__ = [
    "INTEGRATORS",
    "MAX_DURATION",
    "MAX_SAMPLES",
    "MAX_STEPS",
    "MUJOCO_INTEGRATORS",
    "PLANTS",
    "QP_BACKENDS",
    "ControlParams",
    "GAParams",
    "MujocoParams",
    "PlannerParams",
    "PotentialParams",
    "ReactiveQPParams",
    "SimParams",
]

# Field types (wmm.validation): what each field accepts, its range and unit. The upper
# bounds are 10^2 to 10^6 times the defaults: far past any value that still tracks or
# plans (such runs diverge or stall, and say so), and low enough that no product in the
# controller, the integrator, the planner or the run's summary overflows a float (which
# crashed runs: omega_n = 1e200, m1 = 300). Lower bounds > 0 where a reciprocal is taken.
# docs/parameters.md lists each range with the reason.
if TYPE_CHECKING:  # the values the validated types below give, for the type checker
    Stiffness = float
    Exponent = float
    Strength = float
    Length = float
    Margin = float
    Time = float
    Measure = float
    Generations = int
else:
    Stiffness = real(ge=0.0, le=1e6, unit="1/s^2")
    Exponent = real(gt=0.0, le=10.0, unit="-")
    Strength = real(gt=0.0, le=1e6)
    Length = real(gt=0.0, le=1e4, unit="m")
    Margin = real(ge=0.0, le=100.0, unit="m")
    Time = real(ge=0.0, le=1e4, unit="s")
    Measure = real(ge=0.0, le=10.0, unit="-")
    Generations = integer(ge=0, le=100_000)

#: [s] longest simulated time: 2.8 hours, about an hour of computing at the paper run's
#: pace on the development machine; longer is a typing mistake, not a study.
MAX_DURATION = 1e4
#: [steps] most integrator steps of one simulation (duration / dt): at about 150 us a
#: step, 10^8 steps are four hours of computing; ``dt = 5e-324`` crashed (1/dt overflows).
MAX_STEPS = 10**8
#: [samples] most samples one simulation records (duration x control_rate / record_every):
#: at ~100 values a sample (TIAGo), 10^6 samples are about 1 GB of trajectory.
MAX_SAMPLES = 10**6
#: The plants a simulation can step (``SimParams.plant``; :mod:`wmm.sim.plant`).
PLANTS = ("reduced", "mujoco")
#: The integrators of the reduced model (``SimParams.integrator``; :mod:`wmm.sim.adaptive`).
INTEGRATORS = ("adaptive", "reference")
#: MuJoCo's integrators by the names :class:`MujocoParams` takes.
MUJOCO_INTEGRATORS = ("euler", "implicitfast", "implicit", "rk4")


@validated_dataclass(ConfigurationError)
class ControlParams:
    """Task-space computed-torque control, Eqs. (21)-(24).

    Attributes:
        omega_n: [rad/s] natural frequency of the error dynamics of Eq. (23),
            ``e'' + k_v e' + k_p e = 0`` with ``k_p = omega_n^2`` and
            ``k_v = 2 zeta omega_n``. 4 rad/s settles a step in about 1.5 s, ten
            times faster than the planner's motion (20 m in 100 s), with wheel
            torques of a few N m for a 0.1 m error on the paper's robot.
        zeta: [-] damping ratio; 1 is the paper's "critical damping".
        sigma_threshold: [m/rad] smallest singular value of the task Jacobian
            below which the damped inverse engages. The paper's robot has
            sigma_min <= R d / (sqrt(2) b) ~ 0.047 m/rad far from singularities
            (the smaller singular value of the platform rows); 0.01 is below the
            5th percentile of random configurations (0.0138).
        damping_max: [m/rad] largest damping lambda of the damped inverse,
            reached at sigma_min = 0 (variable damping,
            ``lambda^2 = lambda_max^2 (1 - (sigma/threshold)^2)``). It bounds
            ``|J^#| <= max(1/threshold, 1/(2 lambda_max))``; with lambda_max = threshold
            the gain along the weakest direction is exactly sigma/threshold^2, so
            ``|J^#| <= 1/threshold = 100 rad/m`` everywhere and continuous.
        null_damping: [1/s] rate damping of the null-space motion of redundant
            robots (TIAGo): ``v_dot_0 = -null_damping v - null_stiffness (q - q_rest)``.
        null_stiffness: [1/s^2] stiffness of the null-space pull towards the rest posture.
        limit_margin: [rad or m] the null-space term pushes a joint back when it
            comes this close to a URDF limit (redundant robots only).
        limit_stiffness: [1/s^2] stiffness of that push: 100 times the posture
            pull, so that within the margin the limit wins over the rest posture.
        torque_limits: clip the torques to the URDF's effort limits (and flag it).
        hard_limits: redundant robots: an arm joint that would pass a URDF limit is
            held to a velocity damper and the task solved again without it (the
            spring above does not hold a limit against a strong task: TIAGo's
            arm_1_joint went 0.36 rad past its limit on a benchmark scene without
            this; with it no joint leaves its limits on 16 scenes, docs/benchmark.md).
            Off: the spring alone, as before.
    """

    omega_n: real(ge=1e-3, le=1e3, unit="rad/s") = 4.0
    zeta: real(ge=1e-3, le=100.0, unit="-") = 1.0
    sigma_threshold: real(ge=1e-6, le=1.0, unit="m/rad") = 0.01
    damping_max: real(ge=1e-6, le=1.0, unit="m/rad") = 0.01
    null_damping: real(ge=0.0, le=1e3, unit="1/s") = 4.0
    null_stiffness: Stiffness = 4.0
    limit_margin: real(ge=0.0, le=10.0, unit="rad or m") = 0.1
    limit_stiffness: Stiffness = 400.0
    torque_limits: Flag = False
    hard_limits: Flag = True


@validated_dataclass(ConfigurationError)
class SimParams:
    """Closed-loop simulation.

    Attributes:
        dt: [s] fixed RK4 step of the ``reference`` integrator (and of another
            plant). 1 ms resolves the 4 rad/s control loop and the arm's fastest
            free modes with RK4 energy errors below 1e-8.
        control_rate: [Hz] rate of the controller (zero-order hold between
            updates) of the ``reference`` integrator, and the rate at which the
            reference source (the planner) is sampled by both; must divide 1/dt.
            1 kHz, a usual rate for torque control.
        duration: [s] simulated time; 100 s is the paper's (Figs. 3-8).
        max_task_error: [m] stop when the task error |X_d - X| exceeds this
            (divergence); 2 m is well beyond any tracking transient.
        record_every: [control updates] record one sample every so many control updates.
        plant: what the controller acts on (:data:`PLANTS`): ``reduced``, the
            reduced model of Eq. (11) integrated by ``integrator``; or
            ``mujoco``, MuJoCo's contact dynamics of the same URDF
            (:mod:`wmm.sim.mujoco_plant`, with :class:`MujocoParams`), stepped at
            ``dt`` with the torque held.
        integrator: how the reduced model is integrated (:data:`INTEGRATORS`):
            ``reference``, classical RK4 at ``dt`` with the controller at
            ``control_rate`` and its torque held (the scheme of the stored results,
            bit for bit); ``adaptive``, the control law evaluated at every stage of
            an error-controlled Dormand-Prince 5(4) step (:mod:`wmm.sim.adaptive`):
            the same run with a fifth of the model evaluations on the paper's
            scenario (docs/performance.md).
        tolerance: [-] local error tolerance of the ``adaptive`` integrator,
            relative to ``1 + |y|`` per state entry [m, rad, m/s, rad/s]. 1e-11: the
            energy error of a 5 s free motion is then 5.7e-11 relative, below the
            reference integrator's 3.3e-10 (1e-10 gives 6.4e-10, 1e-9 gives 7.7e-9).
        max_step: [s] longest step of the ``adaptive`` integrator. 10 ms: the
            reference source is held to second order between its samples inside a
            step, and the planner's command changes every 10 ms.
    """

    dt: real(gt=0.0, le=0.1, unit="s") = 1e-3
    control_rate: real(ge=0.01, le=1e5, unit="Hz") = 1000.0
    duration: real(gt=0.0, le=MAX_DURATION, unit="s") = 100.0
    max_task_error: Length = 2.0
    record_every: integer(ge=1, le=10**6) = 1
    plant: choice(*PLANTS) = "reduced"
    integrator: choice(*INTEGRATORS) = "adaptive"
    tolerance: real(ge=1e-13, le=1e-2, unit="-") = 1e-11
    max_step: real(gt=0.0, le=1.0, unit="s") = 0.01

    def __post_init__(self) -> None:
        samples = self.duration * self.control_rate / self.record_every
        if samples > MAX_SAMPLES:
            least = math.ceil(self.duration * self.control_rate / MAX_SAMPLES)
            raise FieldError(
                "record_every",
                f"= {self.record_every} keeps {samples:.3g} samples of a {self.duration:g} s run "
                f"at {self.control_rate:g} Hz; at most {MAX_SAMPLES:.0e} (about 1 GB): "
                f"set record_every >= {least}",
            )
        steps = self.duration / self.dt
        if steps > MAX_STEPS:
            raise FieldError(
                "dt",
                f"= {self.dt:g} s makes {steps:.3g} steps of a {self.duration:g} s run; at most "
                f"{MAX_STEPS:.0e}: set dt >= {self.duration / MAX_STEPS:.3g} s",
            )
        ratio = 1.0 / (self.dt * self.control_rate)
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise FieldError(
                "control_rate",
                f"{self.control_rate:g} Hz must divide 1/dt ({1 / self.dt:g} Hz)",
            )

    @property
    def steps_per_control(self) -> int:
        """Integrator steps per control update."""
        return round(1.0 / (self.dt * self.control_rate))


@validated_dataclass(ConfigurationError)
class GAParams:
    """Multi-objective genetic algorithm for redundancy resolution (Section 3, items I-IV).

    Attributes:
        pop_size: [-] NSGA-II population. 40 covers the 6 variables of the
            paper's robot with the repair step; more costs time, not quality
            (measured in docs/redundancy.md).
        max_generations: [-] budget of generations (item I: the search goes on
            until the end-effector error meets the tolerance or this runs out).
        min_generations: [-] generations run even when a feasible solution is
            found at once, so that the objectives are improved.
        patience: [-] stop after this many generations without improvement of
            the chosen solution, once a feasible one exists.
        ee_tolerance: [m] end-effector position error accepted (item I).
        manipulability_threshold: [m^3/rad^3 for the paper's arm] smallest
            accepted Yoshikawa manipulability of the arm's position Jacobian
            (the singularity-avoidance constraint). The paper's arm reaches
            about 0.19 at best; 0.08 keeps ``l2 l3 |sin th3| r >= 0.08``, e.g.
            a reach r of 0.4 m with the elbow at 53 deg, with room for the
            posture to drift while the platform follows (the GA's least-energy
            solutions sit on this boundary).
        joint_margin: [rad or m] candidates keep their arm joints this far
            inside the URDF limits (item II), so that the drift of the posture
            during the motion does not run into a limit at once.
        clearance_margin: [m] smallest accepted robot-obstacle distance (item IV).
        ground_margin: [m] smallest accepted height of the arm's bodies above the
            ground (when ``PotentialParams.ground_rho_0 > 0``): small, so that a
            target near the floor can still be placed (with 0.1 m a target below
            z = 0.14 m was refused).
        trail: [m] when the planner gives the direction of travel, the platform
            must stay at least this far behind the end-effector along it (item IV).
        placement_radius: [m] half-size of the square of platform positions
            searched around the end-effector target: 1 m would do for the paper's
            robot (its end-effector is at most l2 + l3 = 1 m horizontally from
            P_c); 0.3 m more for arms mounted away from the platform point (TIAGo).
        repair_iterations: [-] damped Newton steps that pull each candidate's
            end-effector onto the target (a Lamarckian repair; item I).
        repair_platform_weight: [-] how much stiffer the platform coordinates
            are than the arm joints in the repair (the arm moves first).
        seed: [-] seed of the random generator; the same seed gives the same result.
        time_budget: [s] wall-clock budget of one call: a hundred times a usual
            call (0.04-0.2 s), so that it stops only a search gone wrong; it is
            the one input that makes a result depend on the machine's speed.
    """

    pop_size: integer(ge=4, le=10_000) = 40  # 10^8 would fill the memory before it failed
    max_generations: integer(ge=1, le=100_000) = 60
    min_generations: Generations = 4
    patience: Generations = 4
    ee_tolerance: real(gt=0.0, le=10.0, unit="m") = 0.005
    manipulability_threshold: real(gt=0.0, le=10.0) = 0.08
    joint_margin: real(ge=0.0, le=10.0, unit="rad or m") = 0.1
    clearance_margin: Margin = 0.1
    ground_margin: Margin = 0.01
    trail: Margin = 0.1
    placement_radius: real(ge=1e-3, le=100.0, unit="m") = 1.3
    repair_iterations: integer(ge=0, le=100) = 4
    repair_platform_weight: real(ge=1e-6, le=1e6, unit="-") = 10.0
    seed: integer(ge=0, le=2**32 - 1) = 0
    time_budget: real(gt=0.0, le=3600.0, unit="s") = 5.0


@validated_dataclass(ConfigurationError)
class PotentialParams:
    """The potential field, Eqs. (12)-(14).

    Attributes:
        xi: [J/m^m1] xi_1 of Eq. (13), the global target's attraction (paper: 0.5).
        xi_ga: [J/m^m2] xi_2 of Eq. (13), the GA's temporary target (the paper
            gives one value, xi = 0.5, which wmm takes for xi_1). 30: within D
            the temporary target must outweigh the far target, whose gradient
            is xi_1 |q_tar - q_rob| ~ 10 J/m 20 m away; with 0.5 the GA's
            placement would change the platform's direction by 2 % only, and
            with 30 a 0.3 m offset error pulls as hard as the far target.
        eta: [J m^(2-n)] eta of Eq. (14) (paper: 0.8).
        m1: [-] exponent of the global attraction (paper: 2).
        m2: [-] exponent of the temporary attraction (paper: 2).
        n: [-] exponent of rho_RT in Eq. (14) (paper: 2; 0 is the classic
            potential, selectable with ``repulsion="classic"``).
        rho_0: [m] influence distance of the obstacles (not given). 1 m: twice
            the platform's half-width plus its stopping distance at the speed
            limit (0.4^2 / 2 m = 0.08 m), so the platform turns away before it
            is close, and small enough to pass the 4 m gaps of the paper's field.
        D: [m] distance within which the GA's temporary target attracts (not
            given). 2 m: twice the arm's reach, so the placement the GA finds
            around the current end-effector is always within it.
        repulsion: ``"ge_cui"`` (Eq. 14 with rho_RT^n) or ``"classic"`` (n = 0).
        ground_rho_0: [m] influence distance of the ground plane z = 0 on the
            arm's bodies (Eq. 14 with the ground as the obstacle); 0 turns it
            off. 0.1: the paper's end-effector works 0.4-0.7 m above the ground,
            out of reach of it. A target that puts the arm within it of the
            floor is refused before the run (the repulsion would hold the
            end-effector short: 38 mm for z = 0.1 m), naming a smaller value.
    """

    xi: Strength = 0.5
    xi_ga: real(ge=0.0, le=1e6) = 30.0
    eta: Strength = 0.8
    m1: Exponent = 2.0
    m2: Exponent = 2.0
    n: real(ge=0.0, le=10.0, unit="-") = 2.0
    rho_0: real(ge=1e-3, le=1e3, unit="m") = 1.0
    D: real(ge=1e-3, le=1e3, unit="m") = 2.0
    repulsion: choice("ge_cui", "classic") = "ge_cui"
    ground_rho_0: real(ge=0.0, le=10.0, unit="m") = 0.1

    def __post_init__(self) -> None:
        if 0.0 < self.ground_rho_0 < 1e-3:  # 1 / ground_rho_0 enters the repulsion
            raise FieldError(
                "ground_rho_0", f"must be 0 (off) or at least 0.001 [m], got {self.ground_rho_0!r}"
            )

    @property
    def rt_exponent(self) -> float:
        """The exponent of rho_RT actually used: ``n``, or 0 for the classic potential."""
        return 0.0 if self.repulsion == "classic" else self.n


@validated_dataclass(ConfigurationError)
class PlannerParams:
    """The path generator, Eqs. (15)-(20).

    Attributes:
        rate: [Hz] how often the potential field (FCL distances, gradients) is
            evaluated; the reference is filtered at every control update in between.
        gradient_gain: [m/s per J/m] K_f of Eqs. (15)-(16).
        alpha_max: [-] K of Eq. (20): the gain alpha when tracking is perfect.
        feedback_gain: [1/m^2] the weight of beta = |Z~|^2 in Eq. (20) (the
            paper writes it K_f as well): alpha halves at a tracking error of
            1/sqrt(feedback_gain) (3 cm).
        speed_ee: [m/s] speed limit of the planned end-effector motion.
        speed_platform: [m/s] speed limit of the planned platform motion
            (both parts are scaled by one factor, so they stay coordinated).
        smoothing: [rad/s] natural frequency of the critically damped filter
            that makes the planned velocity and acceleration continuous (the
            computed-torque law needs Xd_ddot).
        goal_tolerance: [m] end-effector distance to the target that counts as arrived.
        goal_hold: [s] time the end-effector must stay within the tolerance and
            slow (below 1 cm/s) before the run ends as "goal reached".
        stall_force: [J/m] gradient norm below which, away from the target,
            the field has a local minimum.
        stall_window: [s] the distance to the goal must fall by
            ``stall_progress`` within this window, else the motion is stalled
            or oscillating.
        stall_progress: [m] see ``stall_window``.
        ga_trigger: [-] arm manipulability (at the measured configuration)
            below which the GA runs again (its constraint is
            GAParams.manipulability_threshold); the GA also runs when an arm
            joint comes within half of GAParams.joint_margin of a limit.
        ga_cooldown: [s] shortest time between two GA runs during the motion.
        manipulability_floor: [-] arm manipulability below which the arm counts
            as near-singular; ``wmm run`` reports the smallest value after the
            start transient (which ends when the robot first tracks its
            reference to 2 cm in a posture the GA accepts). 0.02: the
            controller's damping engages near 0.01 on the paper's arm, the GA
            re-plans below 0.05 and keeps 0.08; the floor sits below them.
        guide: ``"route"``: the attraction of Eq. (13) pulls towards a point
            moving along a global route of the platform (wmm.planning.route;
            docs/planning.md); ``"none"``: the paper's method, towards the target.
        lookahead: [m] arc length of the route between the robot's projection
            and the point the field pulls to. 2 m: the pull xi_1 * 2 = 1 J/m
            per point reaches the speed limit; a bend of radius 2 m is cut by
            at most L^2 / 8R = 0.25 m, inside the route's preferred clearance.
        stray_distance: [m] the route is planned again from where the planner's
            platform point is when it is farther than this from the route.
        passage_slack: [m] with ``guide: route``, the influence distance in a narrow
            passage is the route's clearance there less this, and less at most half the
            clearance above the route's required clearance: the robot may leave the route's
            line by this much, its heading may lag the route's, before an obstacle repels
            it. 0.1: at the route's clearance itself the Ge & Cui repulsion rose from 0 to
            30 J/m within 2 cm, and a platform turned 23 degrees from a door's normal, 0.36 m
            before it, was held there (generated scene 145 of seed 20261216); the half: at a
            door 0.163 m of clearance wide the full 0.1 m left a zone 1.3 cm deep, and the
            platform was held in it by 790 J/m (scene 109, docs/benchmark.md).
        passage_margin: [m] with ``guide: route``, how far inside the route's free
            width the end-effector's subgoal is kept in a narrow passage: its lateral
            offset from the route is at most ``c + w/2 - rho_0 - passage_margin``
            (``c`` the route's clearance there, ``w`` the platform's width, ``rho_0``
            the influence distance used there; docs/planning.md, "Passages"). 0.1: the
            arm's thickest body near the end-effector (the 0.04 m ball) and 6 cm more,
            so that the arm in line with a door is outside the door's influence zone.
        replans: [-] how many times the route is planned again, avoiding the
            place, when the robot stalls on it before the stall ends the run.
        joint_guard: with ``guide: route``, robots without redundancy (the
            paper's, 5 inputs for 5 task coordinates): bound the planned motion by a
            velocity damper per arm joint limit (wmm.planning.limits), on the joints
            the robot will have at the planner's point; the GA's "joint limit"
            trigger fires where it acts.
            Redundant robots keep their limits in the controller
            (ControlParams.hard_limits).
        limit_zone: [rad or m] the damper acts on a joint predicted within this of
            a URDF limit; the GA's "joint limit" trigger fires there too. 0.05: half
            the GA's joint margin (GAParams.joint_margin = 0.1), so that a GA
            placement, 0.1 inside, is outside the zone.
        limit_stop: [rad or m] the damper brings the joint to rest this far inside
            the limit (and pushes it back out of this band). 0.01.
        limit_rate: [rad/s or m/s] the damper's largest rate towards a limit at the
            zone's edge, falling linearly to 0 at ``limit_stop``. 0.5: above the
            0.1-0.3 rad/s the arm's joints turn at while the robot travels at its
            speed limit, so the damper does not brake a joint before the zone.
        limit_horizon: [s] with ``guide: route``, the GA's "joint limit" trigger
            also fires when a joint would be within half of GAParams.joint_margin
            of a limit after this time at its measured rate: a re-placement comes before the limit, not
            at it. 1 s: about the time the platform needs to start moving to a new
            placement (the reference filter's 2/smoothing = 0.5 s, and the field's
            pull).
        singularity_guard: with the joint guard (``guide: route``, a robot without
            redundancy), one more damper on the planned motion: the arm's
            manipulability predicted at the planner's point may fall at most at
            ``singular_rate`` at ``singular_zone``, falling linearly to 0 at
            ``singular_stop`` (wmm.planning.limits). On by default since the full seed's
            benchmark (docs/benchmark.md): without it the paper's robot, which has no
            null space, let its arm go singular between GA placements.
        singular_zone: [-] where the singularity damper starts to act: the GA's
            trigger (``ga_trigger``, 0.05), so the GA is asked for a new placement
            where the damper acts.
        singular_stop: [-] the manipulability at which the planned motion may no longer
            lower it. 0.03: above the floor (0.02) by the linearisation's error over a
            planner period.
        singular_rate: [1/s] the largest rate of decrease of the manipulability at the
            zone's edge. 0.05: the rate measured where a generated scene's arm fell
            through 0.05 to 0.0006 in a generated benchmark scene (about 0.056/s), so the
            damper brakes that fall and leaves the slower changes of a passage alone.
    """

    rate: real(ge=1.0, le=1e5, unit="Hz") = 100.0
    gradient_gain: real(gt=0.0, le=1e6, unit="m/s per J/m") = 1.0
    alpha_max: real(gt=0.0, le=1e3, unit="-") = 1.0
    feedback_gain: real(ge=0.0, le=1e12, unit="1/m^2") = 1000.0
    speed_ee: real(gt=0.0, le=100.0, unit="m/s") = 0.4
    speed_platform: real(gt=0.0, le=100.0, unit="m/s") = 0.4
    smoothing: real(ge=1e-3, le=1e3, unit="rad/s") = 4.0
    goal_tolerance: real(ge=1e-6, le=10.0, unit="m") = 0.005
    goal_hold: Time = 0.5
    stall_force: real(ge=0.0, le=1e6, unit="J/m") = 1e-3
    stall_window: real(gt=0.0, le=1e4, unit="s") = 8.0
    stall_progress: Length = 0.05
    ga_trigger: Measure = 0.05
    ga_cooldown: Time = 2.0
    manipulability_floor: Measure = 0.02
    guide: choice("route", "none") = "route"
    lookahead: real(gt=0.0, le=100.0, unit="m") = 2.0
    stray_distance: real(gt=0.0, le=100.0, unit="m") = 1.5
    passage_slack: real(ge=0.0, le=10.0, unit="m") = 0.1
    passage_margin: real(ge=0.0, le=10.0, unit="m") = 0.1
    replans: integer(ge=0, le=100) = 3
    joint_guard: Flag = True
    limit_zone: real(gt=0.0, le=10.0, unit="rad or m") = 0.05
    limit_stop: real(ge=0.0, le=10.0, unit="rad or m") = 0.01
    limit_rate: real(gt=0.0, le=100.0, unit="rad/s or m/s") = 0.5
    limit_horizon: Time = 1.0
    singularity_guard: Flag = True
    singular_zone: Measure = 0.05
    singular_stop: Measure = 0.03
    singular_rate: real(gt=0.0, le=100.0, unit="1/s") = 0.05

    def __post_init__(self) -> None:
        if self.stall_window < 2.0 / self.rate:  # the window needs two field evaluations
            raise FieldError(
                "stall_window",
                f"{self.stall_window:g} s is shorter than two planner periods (2 / rate = "
                f"{2.0 / self.rate:g} s): the run would stall at its first evaluations",
            )
        if self.limit_stop >= self.limit_zone:
            raise FieldError(
                "limit_stop",
                f"{self.limit_stop:g} must be smaller than limit_zone = {self.limit_zone:g} "
                "(the damper brings a joint to rest inside its zone)",
            )
        if self.singular_stop >= self.singular_zone:
            raise FieldError(
                "singular_stop",
                f"{self.singular_stop:g} must be smaller than singular_zone = "
                f"{self.singular_zone:g} (the damper stops the fall inside its zone)",
            )


@validated_dataclass(ConfigurationError)
class MujocoParams:
    """The MuJoCo plant (:mod:`wmm.sim.mujoco_plant`): what MuJoCo needs that the URDF does not say.

    Attributes:
        timestep: [s] MuJoCo's step; it must divide the simulator's ``dt``
            (MuJoCo takes ``dt / timestep`` steps per simulator step, the torque held).
        integrator: one of :data:`MUJOCO_INTEGRATORS` (MuJoCo's ``option/integrator``).
        wheel_friction: [-] sliding friction coefficient of the drive wheels on
            the floor; every other contact with the floor (casters, platform, arm)
            is frictionless.
        wheel_contact: ``"point"``: each wheel touches the floor at one point,
            through a ball of the wheel's radius R at its centre in place of its
            collision shape: the thin wheel that Eqs. (5)-(6) describe.
            ``"urdf"``: the wheels' URDF collision shapes; the paper robot's
            5 cm wide cylinder touches the floor along a line, MuJoCo puts a
            contact at each end, and a turn scrubs them against each other (a
            yaw torque the reduced model does not have: docs/reproduction.md).
        noslip_iterations: [-] MuJoCo's no-slip post-solver iterations (0: off).
        max_tilt: [rad] a platform tilted further from upright ends the run as
            diverged (it has tipped over).
        joint_limits: enforce the URDF's joint limits (off: the reduced model
            reports limits but does not enforce them, and the plant does the same).
    """

    timestep: real(gt=0.0, le=0.01, unit="s") = 5e-4
    integrator: choice(*MUJOCO_INTEGRATORS) = "implicitfast"
    wheel_friction: real(gt=0.0, le=10.0, unit="-") = 1.0
    wheel_contact: choice("point", "urdf") = "point"
    noslip_iterations: integer(ge=0, le=1000) = 0
    max_tilt: real(gt=0.0, le=math.pi, unit="rad") = 0.3
    joint_limits: Flag = False


#: qpsolvers backends the reactive-QP baseline accepts (both dense and exact for these
#: small problems).
QP_BACKENDS = ("quadprog", "proxqp")


@validated_dataclass(ConfigurationError)
class ReactiveQPParams:
    r"""The reactive-QP baseline (:mod:`wmm.baselines`; docs/baselines.md, Eqs. B1-B8) and its
    velocity tracking (Eq. B9). "RTB" is Robotics Toolbox for Python: ``examples/neo.py``
    (NEO, Haviland & Corke, RA-L 2021), ``examples/holistic_mm_non_holonomic.py`` (the
    holistic controller, RA-L 2022), ``Robot.joint_velocity_damper``, ``jacobm``.

    Attributes:
        rate: [Hz] how often the QP is solved; the torque law of Eq. (B9) runs at
            every control update (1 kHz) on the latest QP solution. 50 Hz: the
            robot moves at most 8 mm between two solutions at 0.4 m/s, a sixth of
            ``obstacle_stop``; measured on the cluttered scenario, 1000, 100, 50
            and 25 Hz arrive within 0.06 s of each other with the smallest
            clearance within 1 mm (docs/baselines.md). RTB's holistic example
            runs at 40 Hz, its NEO example at 100 Hz.
        servo_gain: [1/s] k of the proportional end-effector servo
            ``nu = k (p_d - p_e)``, Eq. (B2). RTB's holistic example: 1.5
            (``p_servo(wTe, Tep, 1.5)``).
        speed_ee: [m/s] largest ``|nu|``. RTB scales the whole solution afterwards
            (``qd *= 0.7 / et``), which can break the dampers' constraints; here
            the servo is clipped instead, at the paper planner's speed limit
            (PlannerParams.speed_ee = 0.4 m/s), so both methods drive equally fast.
        speed_platform: [m/s] largest speed of the platform point along and
            across the heading, ``|u| = |R (w_r + w_l) / 2|`` and ``|d omega|``,
            as four inequality rows (Eq. B8): the planner's
            PlannerParams.speed_platform (0.4 m/s); the URDF's wheel limits alone
            allow 2 m/s and 6.7 rad/s.
        joint_weight: [-] lambda_q, the weight of the arm rates in the cost,
            Eq. (B3): RTB's ``Y = 0.01``.
        error_floor: [m] the error ``e_t`` in the weights ``1/e_t`` (slack) and
            ``lambda_q / e_t`` (platform) is at least this, so that the QP stays
            well conditioned at the goal (RTB divides by the raw error; 1 mm
            caps the slack weight at 1000).
        error_ceiling: [m] and at most this. RTB's examples start a few metres
            from their goal; 20 m from it (the paper's scenario) the raw
            ``1/e_t`` makes the task's slack 20 times cheaper, and the
            end-effector went down to 0.06 m above the floor within 2 s (with
            the ceiling it stays at 0.3-0.43 m; on the cluttered scenario the two
            arrive together). Beyond 1 m the servo is saturated anyway
            (``speed_ee / servo_gain`` = 0.27 m).
        slack_limit: [m/s] bound on each task slack: RTB's 10.
        manipulability_gain: [-] k_m, the weight of the manipulability gradient
            in the cost, Eq. (B4): RTB's 1 (``c = -jacobm``).
        facing_gain: [1/s] k_epsilon of the holistic controller's "face the
            end-effector" term, Eq. (B4): RTB's 0.5. RTB adds ``-k_eps theta`` to
            the cost of a base weighted ``lambda_q / e_t``, which asks for turn
            rates of ``k_eps theta e_t / lambda_q`` (hundreds of rad/s, cut by its
            velocity limits); here the term is scaled by the base's weight, so
            that the turn rate it asks for is ``k_eps sin(theta)``. The sine
            (RTB: theta) has the same slope at 0 and no jump where the
            end-effector passes behind the platform: with theta, a torque was at
            its limit in 43 % of the samples of the paper's scenario (its folded
            start leaves the end-effector behind the platform, and the turn
            flipped), with the sine in 0.3 % (the first 50 ms). The term also
            keeps the arm's first joint near the heading, away from its +-pi limits.
        facing_reach: [m] no facing term while the end-effector is horizontally
            within this of the platform point (its bearing is then noise: the
            paper's start has it on the axis of joint 1).
        limit_influence: [rad] rho_i, joint-limit damper influence distance for
            revolute joints, Eq. (B5): RTB's holistic ``pi = 0.9``.
        limit_stop: [rad] rho_s, the damper's stopping distance: RTB's holistic
            ``ps = 0.1``; it is also the paper GA's joint margin (GAParams.joint_margin).
        limit_influence_prismatic: [m] rho_i for prismatic joints (RTB has one
            value for all; 0.9 m is more than TIAGo's whole 0.35 m torso travel).
        limit_stop_prismatic: [m] rho_s for prismatic joints.
        limit_gain: [rad/s or m/s] eta, the damper's rate at the influence edge: RTB's 1.
        obstacle_influence: [m] d_i, obstacle damper influence distance, Eq. (B6):
            RTB's NEO example ``di = 0.3``.
        obstacle_stop: [m] d_s, the obstacle damper's stopping distance: RTB's ``ds = 0.05``.
        obstacle_gain: [m/s] xi, the damper's approach speed at d_i: RTB's ``xi = 1``.
        ground_influence: [m] influence distance of the ground plane on the
            bodies the arm moves up and down (an addition: wmm's success checks
            count ground contacts). 0.1 m, PotentialParams.ground_rho_0's value;
            0 turns it off.
        ground_stop: [m] its stopping distance: 0.02 m keeps the arm off the
            floor and still reaches targets whose arm posture comes that low
            (the GA accepts 0.01 m, GAParams.ground_margin).
        tracking_gain: [1/s] K of the joint-space computed-torque law
            ``v_dot = K (v_qp - v)``, Eq. (B9): the first-order lag 1/K = 50 ms;
            K >= 4 xi / (d_i - d_s) = 16 makes the approach to an obstacle at
            the damper's rate overdamped (docs/baselines.md), so it does not
            overshoot d_s (a fast turn can still outrun the lag: docs/baselines.md).
        backend: qpsolvers backend: ``"quadprog"`` (Goldfarb-Idnani dual active
            set, dense, exact to round-off) or ``"proxqp"`` (proxsuite).
    """

    rate: real(ge=1.0, le=1e4, unit="Hz") = 50.0
    servo_gain: real(gt=0.0, le=1e3, unit="1/s") = 1.5
    speed_ee: real(gt=0.0, le=100.0, unit="m/s") = 0.4
    speed_platform: real(gt=0.0, le=100.0, unit="m/s") = 0.4
    joint_weight: real(gt=0.0, le=1e6, unit="-") = 0.01
    error_floor: real(gt=0.0, le=100.0, unit="m") = 1e-3
    error_ceiling: real(gt=0.0, le=1e4, unit="m") = 1.0
    slack_limit: real(gt=0.0, le=1e4, unit="m/s") = 10.0
    manipulability_gain: real(ge=0.0, le=1e6, unit="-") = 1.0
    facing_gain: real(ge=0.0, le=1e3, unit="1/s") = 0.5
    facing_reach: real(ge=0.0, le=100.0, unit="m") = 0.05
    limit_influence: real(gt=0.0, le=10.0, unit="rad") = 0.9
    limit_stop: real(ge=0.0, le=10.0, unit="rad") = 0.1
    limit_influence_prismatic: real(gt=0.0, le=10.0, unit="m") = 0.1
    limit_stop_prismatic: real(ge=0.0, le=10.0, unit="m") = 0.01
    limit_gain: real(gt=0.0, le=1e3, unit="rad/s") = 1.0
    obstacle_influence: real(gt=0.0, le=100.0, unit="m") = 0.3
    obstacle_stop: real(ge=0.0, le=100.0, unit="m") = 0.05
    obstacle_gain: real(gt=0.0, le=1e3, unit="m/s") = 1.0
    ground_influence: real(ge=0.0, le=10.0, unit="m") = 0.1
    ground_stop: real(ge=0.0, le=10.0, unit="m") = 0.02
    tracking_gain: real(gt=0.0, le=1e4, unit="1/s") = 20.0
    backend: choice(*QP_BACKENDS) = "quadprog"

    def __post_init__(self) -> None:
        for influence, stop in (
            ("limit_influence", "limit_stop"),
            ("limit_influence_prismatic", "limit_stop_prismatic"),
            ("obstacle_influence", "obstacle_stop"),
        ):
            if not getattr(self, stop) < getattr(self, influence):
                raise FieldError(
                    stop,
                    f"({getattr(self, stop)!r}) must be below {influence} "
                    f"({getattr(self, influence)!r}): the damper divides by their difference",
                )
        if self.ground_influence > 0 and not self.ground_stop < self.ground_influence:
            raise FieldError(
                "ground_stop",
                f"({self.ground_stop!r}) must be below ground_influence "
                f"({self.ground_influence!r}) (or set ground_influence to 0)",
            )
        if not self.error_floor <= self.error_ceiling:
            raise FieldError(
                "error_floor",
                f"({self.error_floor!r}) must not exceed error_ceiling ({self.error_ceiling!r})",
            )
