"""The screen of wmm.collision.screen: a true lower bound, and queries that answer the same."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from wmm.collision import Box, Cylinder, Mesh, RobotGeometry, Scene, Sphere
from wmm.collision.screen import SCREEN_MARGIN, ObstacleBounds, element_radii


@pytest.fixture(scope="module")
def prism_stl(tmp_path_factory):
    path = tmp_path_factory.mktemp("meshes") / "prism.stl"
    trimesh.creation.box(extents=(0.4, 0.9, 0.7)).export(path)
    return str(path)


def mixed_obstacles(rng, n, half_width, mesh):
    out = []
    for i in range(n):
        x, y = rng.uniform(-half_width, half_width, size=2)
        kind = i % 4
        if kind == 0:
            out.append(
                Cylinder(
                    x,
                    y,
                    rng.uniform(0.1, 0.5),
                    height=rng.uniform(0.2, 2.0),
                    z_min=rng.uniform(0, 0.5),
                )
            )
        elif kind == 1:
            out.append(Sphere((x, y, rng.uniform(0.0, 1.5)), rng.uniform(0.05, 0.4)))
        elif kind == 2:
            size = rng.uniform(0.1, 0.8, size=3)
            out.append(Box((x, y, size[2] / 2), size, yaw=rng.uniform(-np.pi, np.pi)))
        else:
            out.append(Mesh(mesh, position=(x, y, 0.35), yaw=rng.uniform(-np.pi, np.pi)))
    return out


def test_lower_bound_is_each_obstacles_point_distance(rng, prism_stl):
    """Exact for the primitives (their own distance_to_point), below it for a mesh."""
    obstacles = mixed_obstacles(rng, 12, 2.0, prism_stl)
    P = rng.uniform([-3, -3, -0.5], [3, 3, 2.5], size=(300, 3))
    for o in obstacles:
        bound = ObstacleBounds([o]).lower_bound(P)
        exact = np.array([o.distance_to_point(p) for p in P])
        if isinstance(o, Mesh):
            assert np.all(bound <= exact + 1e-12)
        else:
            np.testing.assert_allclose(bound, exact, atol=1e-12)
    every = ObstacleBounds(obstacles).lower_bound(P.reshape(30, 10, 3))
    assert every.shape == (30, 10)
    per = np.array([ObstacleBounds([o]).lower_bound(P) for o in obstacles]).min(axis=0)
    np.testing.assert_array_equal(every.ravel(), per)
    assert np.all(ObstacleBounds([]).lower_bound(P) == math.inf)


@pytest.mark.parametrize("robot_name", ["paper_robot", "tiago"])
def test_element_balls_hold_their_elements(request, robot_name):
    """Every box corner, cylinder rim point and hull vertex lies within the element's radius."""
    geometry = RobotGeometry(request.getfixturevalue(robot_name))
    radii = element_radii(geometry.elements)
    kinds = set()
    for e, r in zip(geometry.elements, radii, strict=True):
        kinds.add(e.kind)
        if e.kind == "box":
            corners = (
                0.5 * np.array(e.size) * np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T
            )
            points = corners
        elif e.kind == "cylinder":
            a = np.linspace(0, 2 * np.pi, 32)
            radius, length = e.size
            points = np.concatenate(
                [
                    np.c_[radius * np.cos(a), radius * np.sin(a), np.full(32, z)]
                    for z in (-length / 2, length / 2)
                ]
            )
        elif e.kind == "sphere":
            points = np.array([[e.size[0], 0.0, 0.0]])
        else:
            points = e.hull.vertices
        norms = np.linalg.norm(points, axis=1)
        assert norms.max() <= r * (1 + 1e-12)
        assert norms.max() >= r * (1 - 1e-9)  # and the ball is no larger than it must be
    assert len(kinds) >= 2


@pytest.mark.parametrize("robot_name", ["paper_robot", "tiago"])
def test_screen_is_below_every_pair_distance(request, robot_name, rng, prism_stl):
    """min over a body's elements of (point distance - radius) <= FCL's body-obstacle distance,
    and <= 0 where they overlap (a depth is no distance: the screen only ever skips pairs it
    shows to be apart)."""
    robot = request.getfixturevalue(robot_name)
    geometry = RobotGeometry(robot)
    obstacles = mixed_obstacles(rng, 16, 2.5, prism_stl)
    scene = Scene(obstacles)
    bounds = ObstacleBounds(obstacles)
    checked = 0
    for _ in range(15):
        q = robot.random_configuration(rng, platform_box=2.0)
        every = scene.distances(geometry, q, math.inf, broad_phase=False)
        P = geometry.element_translations
        for pair in every.pairs:
            mine = geometry.body_of_element == pair.body_index
            lower = ObstacleBounds([obstacles[pair.obstacle_index]]).lower_bound(P[mine])
            apart = max(pair.distance, 0.0)
            assert (lower - geometry.element_radii[mine]).min() <= apart + 1e-6
            checked += 1
        least = (bounds.lower_bound(P) - geometry.element_radii).min()
        assert least <= max(every.min_distance, 0.0) + 1e-6
    assert checked > 100


@pytest.mark.parametrize("robot_name", ["paper_robot", "tiago"])
def test_screened_queries_answer_as_fcl_does(request, robot_name, rng, prism_stl):
    """The same reports and clearances with the screen and without, to the last bit; the
    screen answered some of them and not all."""
    robot = request.getfixturevalue(robot_name)
    geometry = RobotGeometry(robot)
    obstacles = mixed_obstacles(rng, 10, 3.0, prism_stl)
    screened, plain = Scene(obstacles), Scene(obstacles, screen=False)
    Q = np.array([robot.random_configuration(rng, platform_box=4.0) for _ in range(40)])
    for rho in (0.3, 1.0):
        for q in Q:
            a = screened.distances(geometry, q, rho)
            b = plain.distances(geometry, q, rho)
            assert [(p.body_index, p.obstacle_index, p.distance) for p in a.pairs] == [
                (p.body_index, p.obstacle_index, p.distance) for p in b.pairs
            ]
            assert a.min_distance == b.min_distance and a.collision == b.collision
            assert np.array_equal(a.q, b.q)
            assert screened.clearance(geometry, q, rho) == plain.clearance(geometry, q, rho)
    for cap in (0.2, 1.1, math.inf):
        assert np.array_equal(
            screened.clearances(geometry, Q, max_distance=cap),
            plain.clearances(geometry, Q, max_distance=cap),
        )
    assert 0 < screened.screened < 4 * len(Q) + 2 * len(Q)
    assert plain.screened == 0


def test_a_screened_batch_leaves_the_geometry_at_its_last_row(paper_robot, rng):
    geometry = RobotGeometry(paper_robot)
    scene = Scene([Cylinder(40.0, 0.0, 0.5)])
    Q = np.array([paper_robot.random_configuration(rng, platform_box=1.0) for _ in range(5)])
    assert np.all(scene.clearances(geometry, Q, max_distance=1.0) == 1.0)
    assert scene.screened == 5
    placed = geometry.element_placements()
    np.testing.assert_array_equal(geometry.q, Q[-1])
    geometry.update(Q[-1])
    np.testing.assert_array_equal(geometry.element_placements(), placed)


def test_margin_keeps_fcl_out_only_where_it_would_find_nothing(paper_robot):
    """A body just inside bound + margin goes to FCL; one beyond it does not."""
    geometry = RobotGeometry(paper_robot, bodies=["ee_link"])
    q = paper_robot.neutral_configuration()
    geometry.update(q)
    (p,) = geometry.element_translations
    r = geometry.element_radii[0]
    for gap, skipped in ((1.0 + SCREEN_MARGIN + 1e-6, 1), (1.0 + SCREEN_MARGIN - 1e-6, 0)):
        scene = Scene([Sphere((p[0] + r + gap + 0.5, p[1], p[2]), 0.5)])
        assert scene.distances(geometry, None, 1.0).pairs == ()
        assert scene.screened == skipped


def test_a_long_batch_is_the_same_in_blocks(paper_robot, rng, monkeypatch, prism_stl):
    """Scene.clearances takes its rows' poses a block at a time: the same answers with
    blocks of 4 rows as in one, the geometry left at the last row, a bad row named."""
    import wmm.collision.scene as scene_module
    from wmm.errors import ConfigurationError

    geometry = RobotGeometry(paper_robot)
    scene = Scene(mixed_obstacles(rng, 8, 2.0, prism_stl))
    Q = np.array([paper_robot.random_configuration(rng, platform_box=3.0) for _ in range(11)])
    whole = {cap: scene.clearances(geometry, Q, cap) for cap in (0.5, math.inf)}
    monkeypatch.setattr(scene_module, "_BLOCK_ROWS", 4)
    for cap, want in whole.items():
        assert np.array_equal(scene.clearances(geometry, Q, cap), want)
        np.testing.assert_array_equal(geometry.q, Q[-1])
    Q[9, 2] = np.nan
    with pytest.raises(ConfigurationError, match="row 9 of Q"):
        scene.clearances(geometry, Q)
