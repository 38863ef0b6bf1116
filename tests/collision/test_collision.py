"""Distance queries (wmm.collision.Scene) against closed forms, brute force and finite differences."""

from __future__ import annotations

import math

import fcl
import numpy as np
import pytest
from helpers import assert_close

from wmm.collision import Box, Cylinder, RobotGeometry, Scene, Sphere

EE_RADIUS = 0.04  # urdf/wmm.urdf: ee_link collision sphere [m]
PLATFORM_HALF = np.array([0.4, 0.25, 0.125])  # 0.8 x 0.5 x 0.25 box [m]
PLATFORM_Z = 0.175  # box centre above P_c [m]
Q_ARM_UP = np.array([0.3, -0.2, 0.4, 0.2, 0.5, -0.6])  # ee well above the ground


def pair_of(report, body, k):
    for p in report.pairs:
        if p.body == body and p.obstacle_index == k:
            return p
    raise AssertionError(
        f"no pair ({body}, {k}) in {[(p.body, p.obstacle_index) for p in report.pairs]}"
    )


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def random_unit(rng, horizontal=False):
    v = rng.normal(size=3)
    if horizontal:
        v[2] = 0.0
    return unit(v)


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def ee_only(paper_robot):
    return RobotGeometry(paper_robot, bodies=["ee_link"])


@pytest.fixture(scope="module")
def platform_only(paper_robot):
    return RobotGeometry(paper_robot, bodies=["base_link"])


@pytest.fixture(scope="module")
def paper_geometry(paper_robot):
    return RobotGeometry(paper_robot)


def check_pair_geometry(p, atol=1e-6):
    """Nearest points |p_r - p_o| = |d|, along the normal, normal of unit length."""
    diff = p.point_robot - p.point_obstacle
    assert_close(np.linalg.norm(p.normal), 1.0, atol=1e-12, what="|normal|")
    assert_close(np.linalg.norm(diff), abs(p.distance), atol=atol, what="|p_r - p_o| vs |d|")
    assert_close(diff, p.distance * p.normal, atol=atol, what="p_r - p_o = d n")


# --------------------------------------------------------------- closed forms
def ee_cases(c, rng):
    """(obstacle, exact distance, exact unit normal) with the ee sphere centred at c."""
    u3 = random_unit(rng, horizontal=True)  # a horizontal direction
    u = u3[:2]
    w = random_unit(rng)
    yaw = rng.uniform(-np.pi, np.pi)
    box_rot = rot_z(yaw)
    size = np.array([0.4, 0.6, 0.8])
    r = EE_RADIUS
    return {
        # cylinder side: axis 0.5 m away horizontally, ee at mid-height
        "cylinder side": (
            Cylinder(*(c[:2] + 0.5 * u), 0.3, height=1.0, z_min=c[2] - 0.5),
            0.5 - 0.3 - r,
            -u3,
        ),
        # cylinder top face 0.25 m below the ee, axis 0.1 m off
        "cylinder top": (
            Cylinder(*(c[:2] + 0.1 * u), 0.3, height=0.5, z_min=c[2] - 0.75),
            0.25 - r,
            np.array([0.0, 0.0, 1.0]),
        ),
        # cylinder rim: 0.12 m outside the rim horizontally, 0.09 m above the top
        "cylinder rim": (
            Cylinder(*(c[:2] + (0.3 + 0.12) * u), 0.3, height=0.5, z_min=c[2] - 0.59),
            0.15 - r,
            unit(np.append(-0.12 * u, 0.09)),
        ),
        "cylinder bottom rim": (
            Cylinder(*(c[:2] - (0.3 + 0.09) * u), 0.3, height=1.0, z_min=c[2] + 0.12),
            0.15 - r,
            unit(np.append(0.09 * u, -0.12)),
        ),
        "sphere": (Sphere(c + 0.5 * w, 0.2), 0.5 - 0.2 - r, -w),
        "box face": (
            Box(c - box_rot @ [0.2 + 0.3, 0.0, 0.0], size, yaw),
            0.3 - r,
            box_rot @ [1.0, 0.0, 0.0],
        ),
        "box edge": (
            Box(c - box_rot @ [0.2 + 0.09, 0.3 + 0.12, 0.0], size, yaw),
            0.15 - r,
            box_rot @ unit([0.09, 0.12, 0.0]),
        ),
        "box corner": (
            Box(c - box_rot @ [0.2 + 0.02, -(0.3 + 0.03), 0.4 + 0.06], size, yaw),
            0.07 - r,
            box_rot @ unit([0.02, -0.03, 0.06]),
        ),
    }


def test_ee_sphere_distances_match_closed_forms(paper_robot, ee_only, rng):
    """The ee_link sphere (r = 0.04 at ee_position(q)) against cylinder side/top/rim, sphere, box."""
    for _ in range(5):
        q = Q_ARM_UP + rng.uniform(-0.3, 0.3, size=6)
        c = paper_robot.ee_position(q)
        for name, (obstacle, exact, normal) in ee_cases(c, rng).items():
            report = Scene([obstacle]).distances(ee_only, q, max_distance=1.0)
            p = pair_of(report, "ee_link", 0)
            assert_close(p.distance, exact, atol=1e-9, what=f"{name}: distance")
            assert_close(obstacle.distance_to_point(c) - EE_RADIUS, exact, atol=1e-12, what=name)
            assert_close(p.normal, normal, atol=1e-9, what=f"{name}: normal")
            assert_close(p.point_robot, c - EE_RADIUS * normal, atol=1e-9, what=f"{name}: p_robot")
            assert_close(
                obstacle.distance_to_point(p.point_obstacle), 0.0, atol=1e-9, what=f"{name}: p_obs"
            )
            check_pair_geometry(p, atol=1e-9)
            assert not p.in_collision and not report.collision


def rectangle_distance(p_xy, centre_xy, phi, half_xy):
    local = rot_z(phi)[:2, :2].T @ (np.asarray(p_xy) - centre_xy)
    return float(np.linalg.norm(np.maximum(np.abs(local) - half_xy, 0.0)))


def test_platform_box_to_cylinder_side_and_top(paper_robot, platform_only, rng):
    """The 0.8 x 0.5 x 0.25 platform box (z in [0.05, 0.30]) against cylinders at random headings.

    Box-cylinder has no closed form in FCL: libccd's GJK (tolerance 1e-6, not
    settable from python-fcl) is exact to ~1e-7 typically, ~2e-4 m at worst
    (a flat face against the curved side), docs/collision.md.
    """
    errors, normal_errors = [], []
    for _ in range(60):
        q = paper_robot.random_configuration(rng, platform_box=3.0)
        pc, phi = q[:2], q[2]
        # side: a tall cylinder spans the box's height; the distance is the 2-D one
        centre = pc + rng.uniform(0.9, 1.5) * random_unit(rng, horizontal=True)[:2]
        radius = rng.uniform(0.1, 0.4)
        local = rot_z(phi)[:2, :2].T @ (centre - pc)
        nearest_local = np.clip(local, -PLATFORM_HALF[:2], PLATFORM_HALF[:2])
        exact = float(np.linalg.norm(local - nearest_local)) - radius
        exact_normal = np.append(rot_z(phi)[:2, :2] @ unit(nearest_local - local), 0.0)
        report = Scene([Cylinder(*centre, radius)]).distances(platform_only, q, max_distance=2.0)
        p = pair_of(report, "base_link", 0)
        errors.append(p.distance - exact)
        normal_errors.append(np.linalg.norm(p.normal - exact_normal))
        check_pair_geometry(p)
        # top: a cylinder hanging above the platform, its bottom face 0.1 m above the top
        top = PLATFORM_Z + PLATFORM_HALF[2]
        hanging = Cylinder(*(pc + 0.1 * random_unit(rng, horizontal=True)[:2]), 0.2, 0.5, top + 0.1)
        p = pair_of(Scene([hanging]).distances(platform_only, q, 2.0), "base_link", 0)
        assert_close(p.distance, 0.1, atol=1e-6, what="platform top")
        assert_close(p.normal, [0.0, 0.0, -1.0], atol=1e-6, what="platform top normal")
    errors = np.array(errors)
    assert np.median(np.abs(errors)) < 1e-6, np.median(np.abs(errors))
    assert np.all(np.abs(errors) < 5e-4), np.abs(errors).max()
    assert np.all(errors > -1e-9)  # GJK's witness points lie on the shapes: never an underestimate
    assert max(normal_errors) < 1e-2, max(normal_errors)


# ------------------------------------------------------------- penetration
def test_penetrating_pairs_are_collisions_with_depth(paper_robot, ee_only, rng):
    """A sphere partly inside an obstacle: distance = sdf(centre) - r <= 0, flag set."""
    for _ in range(10):
        q = Q_ARM_UP + rng.uniform(-0.3, 0.3, size=6)
        c = paper_robot.ee_position(q)
        u = random_unit(rng, horizontal=True)[:2]
        depth = rng.uniform(0.005, 0.07)  # up to past the sphere's centre
        cases = [
            Cylinder(*(c[:2] + (0.3 + EE_RADIUS - depth) * u), 0.3, height=1.0, z_min=c[2] - 0.5),
            Sphere(c + (0.2 + EE_RADIUS - depth) * random_unit(rng), 0.2),
            Box(c - [0.2 + EE_RADIUS - depth, 0.0, 0.0], (0.4, 0.6, 0.8)),
        ]
        for obstacle in cases:
            report = Scene([obstacle]).distances(ee_only, q, max_distance=1.0)
            p = pair_of(report, "ee_link", 0)
            exact = obstacle.distance_to_point(c) - EE_RADIUS
            assert_close(exact, -depth, atol=1e-12)
            assert p.in_collision and report.collision
            assert p.distance <= 0.0
            assert_close(p.distance, exact, atol=1e-6, what=f"{type(obstacle).__name__} depth")
            assert report.min_distance == p.distance
            check_pair_geometry(p, atol=1e-6)


def test_deep_penetration_skips_epa_and_is_reported(
    paper_robot, paper_geometry, ee_only, monkeypatch
):
    """A body on an obstacle's axis, deep inside: MPR's depth (EPA would take ~0.5 s), d <= 0.

    The robot at the origin inside a cylinder of radius 0.3 around the origin:
    link_1 (r = 0.04) is coaxial with it, and the ee sphere is put at its centre.
    The guard is checked by recording which pairs get FCL's signed query (EPA),
    not by timing it.
    """
    import fcl

    q = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    scene = Scene([Cylinder(0.0, 0.0, 0.3)])
    signed_elements = []
    real_distance = fcl.distance
    element_of_object = {id(e.object): k for k, e in enumerate(paper_geometry.elements)}

    def recording_distance(o1, o2, request=None, result=None):
        if request is not None and request.enable_signed_distance:
            signed_elements.append(element_of_object.get(id(o1), element_of_object.get(id(o2))))
        return real_distance(o1, o2, request, result)

    monkeypatch.setattr(fcl, "distance", recording_distance)
    report = scene.distances(paper_geometry, q, max_distance=1.0)
    monkeypatch.undo()
    link_1_index = paper_geometry.body_index("link_1")
    link_1_elements = set(np.flatnonzero(paper_geometry.body_of_element == link_1_index))
    assert not link_1_elements & set(signed_elements), "EPA ran on the deep link_1 pair"
    assert signed_elements, "no pair got the signed query: the shallow pairs should"
    link_1 = pair_of(report, "link_1", 0)
    assert link_1.in_collision and link_1.distance < -scene.exact_depth_limit
    assert report.collision and report.min_distance <= link_1.distance
    for p in report.pairs:
        assert p.in_collision == (p.distance <= 0.0)
        check_pair_geometry(p, atol=1e-6)
    assert_close(scene.clearance(paper_geometry, q), report.min_distance, atol=0.0)
    # the ee sphere at the centre: FCL's sphere-cylinder closed form gives the exact depth
    ee_only.set_body_placement("ee_link", translated(np.eye(3), [0.0, 0.0, 1.0]))
    p = pair_of(scene.distances(ee_only, None, 1.0), "ee_link", 0)
    assert_close(p.distance, -(0.3 + EE_RADIUS), atol=1e-12, what="sphere at the axis")
    assert_close(np.linalg.norm(p.normal), 1.0, atol=1e-12)


def test_exact_and_contact_depths_agree_for_shallow_overlaps(paper_robot, paper_geometry, rng):
    """exact_depth_limit = 0 (MPR only) and inf (EPA only) on shallow sphere and face contacts."""
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    for depth in rng.uniform(0.005, 0.04, size=5):
        obstacles = [Cylinder(0.4 + 0.2 - depth, rng.uniform(-0.1, 0.1), 0.2)]  # the front face
        epa = Scene(obstacles, exact_depth_limit=math.inf).distances(paper_geometry, q, 1.0)
        mpr = Scene(obstacles, exact_depth_limit=0.0).distances(paper_geometry, q, 1.0)
        for exact in (pair_of(epa, "base_link", 0), pair_of(mpr, "base_link", 0)):
            assert exact.in_collision
            assert_close(exact.distance, -depth, atol=1e-6, what="platform face depth")
            assert_close(exact.normal, [-1.0, 0.0, 0.0], atol=1e-5)
            check_pair_geometry(exact)


def test_platform_in_collision_is_reported(paper_robot, paper_geometry):
    """The platform's front face (x = +0.4 m) 0.1 m inside a cylinder: collision, d = -0.1."""
    q = np.array([1.0, 2.0, 0.0, 0.0, 0.3, -1.2])
    scene = Scene([Cylinder(1.0 + 0.5, 2.0, 0.2), Cylinder(-3.0, 2.0, 0.3)])
    report = scene.distances(paper_geometry, q, max_distance=1.0)
    assert report.collision
    p = pair_of(report, "base_link", 0)
    assert p.in_collision
    assert_close(p.distance, -0.1, atol=1e-6, what="platform penetration")
    assert_close(p.normal, [-1.0, 0.0, 0.0], atol=1e-6)
    assert report.min_distance <= p.distance <= 0.0
    assert report.nearest_obstacle == 0
    clearance = scene.clearance(paper_geometry, q)
    assert clearance <= 0.0
    assert_close(clearance, report.min_distance, atol=1e-12)


def test_collision_flag_agrees_with_fcl_collide(paper_robot, paper_geometry, rng):
    """On random poses in a dense field, in_collision <=> fcl.collide, and never d > 0 when colliding."""
    scene = random_scene(rng, 60, half_width=2.0)
    request = fcl.CollisionRequest()
    n_collisions = 0
    for _ in range(40):
        q = paper_robot.random_configuration(rng, platform_box=1.5)
        report = scene.distances(paper_geometry, q, max_distance=0.5)
        seen = {(p.body_index, p.obstacle_index): p for p in report.pairs}
        for element in paper_geometry.elements:
            for k, obj in enumerate(scene.collision_objects):
                colliding = fcl.collide(element.object, obj, request, fcl.CollisionResult()) > 0
                if colliding:
                    n_collisions += 1
                    p = seen[element.body_index, k]
                    assert p.in_collision and p.distance <= 0.0
        for p in report.pairs:
            if p.in_collision:
                body = [e for e in paper_geometry.elements if e.body_index == p.body_index]
                obj = scene.collision_objects[p.obstacle_index]
                assert any(fcl.collide(e.object, obj, request, fcl.CollisionResult()) for e in body)
        assert report.collision == any(p.in_collision for p in report.pairs)
    assert n_collisions > 10  # the test saw collisions


# ------------------------------------------------------ gradient of distance
def translated(rotation, position):
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = position
    return T


def fd_normal(scene, geometry, body, k, pose, h):
    grad = np.empty(3)
    for i in range(3):
        d = []
        for s in (+1.0, -1.0):
            T = pose.copy()
            T[i, 3] += s * h
            geometry.set_body_placement(body, T)
            d.append(pair_of(scene.distances(geometry, None, np.inf), body, k).distance)
        grad[i] = (d[0] - d[1]) / (2 * h)
    geometry.set_body_placement(body, pose)
    return grad


@pytest.mark.parametrize(
    ("body", "h", "atol"),
    # the ee sphere has FCL's closed forms; the box and the cylinder go through
    # GJK, whose ~1e-6 m noise needs a larger step and whose normals are good
    # to ~5e-3 (docs/collision.md)
    [("ee_link", 1e-4, 1e-7), ("base_link", 1e-2, 1e-2), ("link_2", 1e-2, 1e-2)],
)
def test_normal_is_gradient_of_distance(paper_robot, paper_geometry, rng, body, h, atol):
    """n = d(distance)/d(translation of the body), by central differences."""
    # compact obstacles centred at z = 1 m; bodies 1.4-1.8 m away never touch them
    scene = Scene(
        [
            Cylinder(0.0, 0.0, 0.3, height=0.6, z_min=0.7),
            Sphere((0.0, 0.0, 1.0), 0.25),
            Box((0.0, 0.0, 1.0), (0.5, 0.3, 0.6), yaw=0.4),
        ]
    )
    geometry = paper_geometry
    for k, obstacle in enumerate(scene.obstacles):
        for _ in range(4):
            rotation = rot_z(rng.uniform(-np.pi, np.pi)) @ _rot_y(rng.uniform(-1.0, 1.0))
            direction = random_unit(rng)
            centre = obstacle.translation + rng.uniform(1.4, 1.8) * direction
            pose = translated(rotation, centre)
            geometry.set_body_placement(body, pose)
            p = pair_of(scene.distances(geometry, None, np.inf), body, k)
            assert p.distance > 0.0
            grad = fd_normal(scene, geometry, body, k, pose, h=h)
            assert_close(grad, p.normal, atol=atol, what=f"{body} vs obstacle {k}: grad d")
    geometry.update(paper_robot.neutral_configuration())


def _rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def test_normal_is_gradient_in_penetration(ee_only, rng):
    """Inside an obstacle the signed distance's gradient is the normal too (pushes the body out)."""
    paper_geometry = ee_only
    scene = Scene([Cylinder(0.0, 0.0, 0.3), Sphere((0.0, 0.0, 1.0), 0.25)])
    for k, obstacle in enumerate(scene.obstacles):
        for _ in range(3):
            direction = random_unit(rng, horizontal=(k == 0))
            reach = (0.3 if k == 0 else 0.25) + EE_RADIUS - 0.03
            centre = obstacle.translation + reach * direction
            pose = translated(np.eye(3), centre)
            paper_geometry.set_body_placement("ee_link", pose)
            p = pair_of(scene.distances(paper_geometry, None, np.inf), "ee_link", k)
            assert p.in_collision and p.distance < 0.0
            # EPA's depth is good to ~1e-6, its witness points to ~2e-3
            grad = fd_normal(scene, paper_geometry, "ee_link", k, pose, h=1e-2)
            assert_close(grad, p.normal, atol=5e-3, what="grad of signed distance")
            assert_close(p.normal, direction, atol=5e-3, what="normal points out")


# ------------------------------------------------------------- broad phase
def random_scene(rng, n, half_width):
    obstacles = []
    for _ in range(n):
        x, y = rng.uniform(-half_width, half_width, size=2)
        kind = rng.integers(3)
        if kind == 0:
            obstacles.append(Cylinder(x, y, rng.uniform(0.1, 0.4), height=rng.uniform(0.2, 2.0)))
        elif kind == 1:
            obstacles.append(Sphere((x, y, rng.uniform(0.0, 1.5)), rng.uniform(0.05, 0.3)))
        else:
            size = rng.uniform(0.1, 0.6, size=3)
            obstacles.append(Box((x, y, size[2] / 2), size, yaw=rng.uniform(-np.pi, np.pi)))
    return Scene(obstacles)


@pytest.mark.parametrize(("n", "max_distance"), [(5, 1.0), (40, 0.3), (40, 1.0), (150, 0.6)])
def test_broad_phase_returns_exactly_the_pairs_within_max_distance(
    paper_robot, paper_geometry, rng, n, max_distance
):
    """Same pairs, same numbers as the brute force over every element-obstacle pair."""
    scene = random_scene(rng, n, half_width=0.5 * math.sqrt(n) + 1.0)
    total = 0
    for _ in range(10):
        q = paper_robot.random_configuration(rng, platform_box=0.5 * math.sqrt(n))
        fast = scene.distances(paper_geometry, q, max_distance)
        slow = scene.distances(paper_geometry, q, max_distance, broad_phase=False)
        every = scene.distances(paper_geometry, q, np.inf, broad_phase=False)
        keys = [(p.body_index, p.obstacle_index) for p in fast.pairs]
        assert keys == [(p.body_index, p.obstacle_index) for p in slow.pairs]
        assert keys == [
            (p.body_index, p.obstacle_index) for p in every.pairs if p.distance < max_distance
        ]
        assert np.array_equal(fast.distance_matrix(n), slow.distance_matrix(n))
        assert fast.min_distance == slow.min_distance
        assert fast.nearest_body == slow.nearest_body
        assert slow.narrow_phase_calls == len(paper_geometry.elements) * n
        total += len(keys)
    assert total > 0


def _report_arrays(report):
    return [
        (p.body_index, p.obstacle_index, p.element_index, p.distance, p.in_collision)
        for p in report.pairs
    ], [np.concatenate([p.point_robot, p.point_obstacle, p.normal]) for p in report.pairs]


@pytest.mark.parametrize("robot_name", ["paper", "tiago"])
def test_the_pair_screen_is_the_traversal_to_the_last_bit(
    robot_name, paper_robot, tiago, rng, tmp_path, monkeypatch
):
    """Scene.distances screening pair by pair (PAIR_SCREEN_MAX) and by FCL's traversal: the
    same pairs, elements, distances, points and normals, bit for bit, with the elements'
    poses placed or deferred (as the field defers them), in contact too, among obstacles of
    every kind; the pair screen computes fewer pairs."""
    import trimesh

    from wmm.collision import Mesh
    from wmm.collision import scene as scene_module

    robot = paper_robot if robot_name == "paper" else tiago
    geometry = RobotGeometry(robot)
    mesh = tmp_path / "block.stl"
    trimesh.creation.box(extents=(0.5, 0.3, 0.6)).export(mesh)
    scene = random_scene(rng, 24, half_width=3.0)
    scene = Scene([*scene.obstacles, Mesh(str(mesh), position=(0.8, -0.9, 0.3), yaw=0.4)])
    limit = scene_module.PAIR_SCREEN_MAX
    assert len(geometry.elements) * len(scene) <= limit
    calls = {"pairs": 0, "traversal": 0}
    contacts = 0
    for i in range(40):
        q = robot.random_configuration(rng, platform_box=3.0)
        deferred = i % 2 == 1
        got = {}
        for way, pairs in (("pairs", limit), ("traversal", 0)):
            monkeypatch.setattr(scene_module, "PAIR_SCREEN_MAX", pairs)
            if deferred:
                R, p, _ = geometry.element_poses(q)
                geometry.defer_element_poses(R, p)
                report = scene.distances(geometry, None, 0.8, screen=False)
            else:
                report = scene.distances(geometry, q, 0.8)
            got[way] = _report_arrays(report)
            calls[way] += report.narrow_phase_calls
            contacts += report.collision
        assert got["pairs"][0] == got["traversal"][0]
        for a, b in zip(got["pairs"][1], got["traversal"][1], strict=True):
            assert np.array_equal(a, b)
    assert contacts > 0 and calls["pairs"] < calls["traversal"], (contacts, calls)


def test_place_elements_places_those_only(paper_robot, paper_geometry, rng):
    """The pair screen's partial placement: the elements asked for at their deferred poses,
    the others where they were, and a later sync places them all."""
    geometry = RobotGeometry(paper_robot)
    geometry.update(paper_robot.random_configuration(rng))
    before = geometry.element_placements()
    R, p, _ = geometry.element_poses(paper_robot.random_configuration(rng))
    geometry.defer_element_poses(R, p)
    geometry.place_elements([1])
    moved = [np.array(e.object.getTranslation()) for e in geometry.elements]
    assert np.array_equal(moved[1], p[1])
    for k in range(len(moved)):
        if k != 1:
            assert np.array_equal(moved[k], before[k, :3, 3])
    after = geometry.element_placements()  # syncs
    assert np.array_equal(after[:, :3, 3], p) and np.array_equal(after[:, :3, :3], R)


def test_broad_phase_work_grows_sublinearly(paper_robot, paper_geometry, rng):
    """At constant obstacle density, narrow-phase calls stay flat while N grows 64x."""
    q = np.array([0.0, 0.0, 0.3, 0.5, 0.3, -1.2])
    calls = {}
    for n in (16, 1024):
        half = 0.5 * math.sqrt(n / 0.25)  # 0.25 obstacles per m^2
        obstacles = []
        while len(obstacles) < n:
            x, y = rng.uniform(-half, half, size=2)
            if math.hypot(x, y) > 1.5:  # keep the robot's own spot free
                obstacles.append(Cylinder(x, y, 0.3))
        report = Scene(obstacles).distances(paper_geometry, q, max_distance=1.0)
        calls[n] = report.narrow_phase_calls
    brute_1024 = len(paper_geometry.elements) * 1024
    assert calls[1024] <= 4 * max(calls[16], 4), calls
    assert calls[1024] < 0.01 * brute_1024, calls


# ----------------------------------------------------------------- clearance
def test_clearance_matches_report_and_batch(paper_robot, paper_geometry, rng):
    scene = random_scene(rng, 30, half_width=4.0)
    Q = np.array([paper_robot.random_configuration(rng, platform_box=3.0) for _ in range(25)])
    batch = scene.clearances(paper_geometry, Q)
    capped = scene.clearances(paper_geometry, Q, max_distance=0.2)
    assert batch.shape == (25,)
    for q, c, c_capped in zip(Q, batch, capped, strict=True):
        every = scene.distances(paper_geometry, q, np.inf)
        assert_close(c, every.min_distance, atol=1e-12, what="clearance vs report")
        assert_close(c, scene.clearance(paper_geometry, q), atol=0.0)
        assert_close(c_capped, min(every.min_distance, 0.2), atol=1e-12, what="capped")
        assert (c <= 0.0) == every.collision
    assert (batch <= 0).any() and (batch > 0).any()  # both regimes exercised
    assert_close(scene.clearances(paper_geometry, Q), batch, atol=0.0, what="deterministic")


def _swept_path(robot, rng, waypoints, rows):
    """A smooth path through ``waypoints`` random configurations, ``rows`` samples."""
    Q = np.array([robot.random_configuration(rng, platform_box=3.0) for _ in range(waypoints)])
    s = np.linspace(0.0, waypoints - 1.0, rows)
    return np.column_stack([np.interp(s, np.arange(waypoints), Q[:, j]) for j in range(Q.shape[1])])


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_paths_clearances_are_the_traversals_with_fewer_pairs(paper_robot, seed, monkeypatch):
    """Along a path (a run's samples, ``path=True``), Scene.clearances computes only the pairs
    its motion bound leaves in doubt (issue 13): the same numbers, bit for bit, as the
    traversal at each row (Scene.clearance), the nearest pair changing along the way, with
    contacts and two jumps on it, with a quarter of the brute-force pairs or fewer."""
    rng = np.random.default_rng(seed)
    geometry = RobotGeometry(paper_robot)
    scene = random_scene(rng, 30, half_width=4.0)
    Q = _swept_path(paper_robot, rng, 6, 400)
    Q[[100, 250]] = [paper_robot.random_configuration(rng, platform_box=3.0) for _ in range(2)]
    calls = []
    real = fcl.distance
    monkeypatch.setattr(fcl, "distance", lambda *a: calls.append(1) or real(*a))
    swept = scene.clearances(geometry, Q, path=True)
    pairs = len(calls)
    monkeypatch.setattr(fcl, "distance", real)
    np.testing.assert_array_equal(geometry.q, Q[-1])  # left at the last row
    per_row = np.array([scene.clearance(geometry, q) for q in Q])
    np.testing.assert_array_equal(swept, per_row)
    nearest = {
        (r.nearest_body, r.nearest_obstacle)
        for r in (scene.distances(geometry, q, np.inf) for q in Q[::10])
    }
    assert len(nearest) >= 3, nearest  # the bound was tested where the nearest pair changes
    assert (swept <= 0.0).any() and (swept > 0.0).any()  # contacts and clear rows
    assert pairs < 0.25 * len(Q) * len(geometry.elements) * len(scene), pairs


def test_rows_that_are_no_path_are_left_to_the_traversal(paper_robot, rng, monkeypatch):
    """A population's rows are far apart: pair by pair, each would compute nearly every pair
    (a review measured 100 -> 1,256 us a row), so ``clearances`` without ``path`` keeps the
    traversal; and a path of two far rows computes at most one pair a row more than there
    are elements before it takes the traversal too."""
    import wmm.collision.scene as scene_module

    geometry = RobotGeometry(paper_robot)
    scene = random_scene(rng, 64, half_width=4.0)
    Q = np.array([paper_robot.random_configuration(rng, platform_box=3.0) for _ in range(20)])
    want = np.array([scene.clearance(geometry, q) for q in Q])
    monkeypatch.setattr(scene_module.Scene, "_swept_clearances", None)  # not called
    np.testing.assert_array_equal(scene.clearances(geometry, Q), want)
    monkeypatch.undo()
    calls, traversals = [], []
    real, traverse = fcl.distance, scene_module.Scene._clearance

    def counted(self, *a):  # the traversal's own narrow phase is not the swept rows'
        traversals.append(1)
        monkeypatch.setattr(fcl, "distance", real)
        try:
            return traverse(self, *a)
        finally:
            monkeypatch.setattr(fcl, "distance", lambda *a: calls.append(1) or real(*a))

    monkeypatch.setattr(scene_module.Scene, "_clearance", counted)
    monkeypatch.setattr(fcl, "distance", lambda *a: calls.append(1) or real(*a))
    far = scene.clearances(geometry, Q, path=True)
    monkeypatch.setattr(fcl, "distance", real)
    np.testing.assert_array_equal(far, want)
    pairs = len(geometry.elements) * len(scene)
    assert len(calls) <= pairs + (len(Q) - 1) * len(geometry.elements), len(calls)
    assert len(traversals) >= len(Q) // 2, len(traversals)  # the jumps took the traversal


def test_empty_scene_and_far_obstacles(paper_robot, paper_geometry):
    q = paper_robot.neutral_configuration()
    empty = Scene([])
    report = empty.distances(paper_geometry, q, 1.0)
    assert report.pairs == () and report.min_distance == math.inf and not report.collision
    assert report.nearest_body is None and report.nearest_obstacle is None
    assert empty.clearance(paper_geometry, q) == math.inf
    far = Scene([Cylinder(50.0, 0.0, 0.5)])
    assert far.distances(paper_geometry, q, 1.0).pairs == ()
    # the arm stretched along +x: the ee sphere reaches x = 1.0 + 0.04
    assert_close(far.clearance(paper_geometry, q), 50.0 - 0.5 - 1.04, atol=1e-9)
    assert far.clearance(paper_geometry, q, max_distance=1.0) == 1.0


def test_report_fields(paper_robot, paper_geometry):
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    scene = Scene([Cylinder(1.2, 0.0, 0.3), Sphere((-1.0, 0.0, 0.5), 0.2)])
    report = scene.distances(paper_geometry, q, 1.0)
    assert report.body_names == paper_geometry.body_names
    assert len(report.body_nearest) == len(report.body_names)
    for body, nearest in zip(report.body_names, report.body_nearest, strict=True):
        pairs = report.for_body(body)
        if pairs:
            assert nearest == min(pairs, key=lambda p: p.distance)
        else:
            assert nearest is None
    assert report.nearest == min(report.pairs, key=lambda p: p.distance)
    assert report.min_distance == report.nearest.distance
    assert_close(report.q, q, atol=0.0)
    p = report.pairs[0]
    for a in (p.point_robot, p.point_obstacle, p.normal, report.q):
        with pytest.raises(ValueError):
            a[0] = 1.0
    pairs = [(p.body_index, p.obstacle_index) for p in report.pairs]
    assert pairs == sorted(pairs)


def test_ground_distance_matches_fcl_to_a_slab(paper_robot, tiago, rng):
    """The exact lowest point of every element equals FCL's distance to a slab under z = 0."""
    from wmm.collision import Box, RobotGeometry, Scene, ground_distances

    slab = Scene([Box((0.0, 0.0, -50.0), (1000.0, 1000.0, 100.0))])
    checked = 0
    for robot in (paper_robot, tiago):
        geometry = RobotGeometry(robot)
        for _ in range(10):
            q = robot.random_configuration(rng)
            q[2] = rng.uniform(-np.pi, np.pi)
            R, p, _ = geometry.element_poses(q)
            ground = ground_distances(geometry, R, p)
            geometry.set_element_poses(R, p)
            report = slab.distances(geometry, None, max_distance=np.inf)
            for pair in report.pairs:
                d = ground.distance[pair.body_index]
                if d > 1e-3:  # above the ground: FCL's distance is the height of the lowest point
                    assert abs(pair.distance - d) < 2e-5, (robot.name, pair.body, pair.distance, d)
                    assert abs(ground.point[pair.body_index][2] - d) < 1e-9
                    checked += 1
    assert checked > 50


def test_ground_heights_are_ground_distances_to_the_last_bit(paper_robot, tiago, rng):
    """The vectorised heights (the field and the clearance checks use them) are the
    per-element ground distances exactly, for primitives (paper's robot) and hulls (TIAGo),
    in any pose including tilted and upside-down elements."""
    from wmm.collision import RobotGeometry, ground_distances, ground_heights

    for robot in (paper_robot, tiago):
        geometry = RobotGeometry(robot)
        kinds = {e.kind for e in geometry.elements}
        assert kinds >= ({"box", "cylinder"} if robot is paper_robot else {"convex"})
        for _ in range(200):
            q = robot.random_configuration(rng)
            q[2] = rng.uniform(-np.pi, np.pi)
            R, p, _ = geometry.element_poses(q)
            if rng.uniform() < 0.5:  # arbitrary orientations as well (a translated placement)
                R = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in R])
            heights = ground_heights(geometry, R, p)
            expected = ground_distances(geometry, R, p).distance
            assert heights.shape == (geometry.n_bodies,)
            np.testing.assert_array_equal(heights, expected)
