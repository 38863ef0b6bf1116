"""The meshcat view without a browser: placements, camera, animation, files, errors.

Scenes are drawn into an :class:`~wmm.viz.OfflineWindow`, whose scene tree is
meshcat's own server code: the tests read back what a browser would receive.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from helpers import assert_close

import wmm
from wmm.collision import Box, Cylinder, Sphere
from wmm.errors import OutputError, ViewerError
from wmm.viz import (
    Camera,
    Markers,
    OfflineWindow,
    Recording,
    SceneView,
    atomic_write_text,
    frame_box,
    network_urls,
    offline_visualizer,
    scene_html,
    write_html,
)
from wmm.viz.camera import box_corners
from wmm.viz.geometry import CYLINDER_Y_TO_Z, load_mesh, obstacle_bounds, obstacle_kind

#: Table III of the paper, 2 m tall.
PAPER_OBSTACLES = [
    Cylinder(5.5, -1.0, 2.0),
    Cylinder(-3.0, 7.0, 3.0),
    Cylinder(5.5, 10.0, 2.0),
    Cylinder(16.0, 10.0, 3.0),
]
Q_PAPER = np.array([-2.2, -4.5, 1.13, 0.0, 0.3, -1.2])


# ---------------------------------------------------------------- tree helpers
def _node(window: OfflineWindow, path: str):
    node = window.tree
    for part in [p for p in path.split("/") if p]:
        assert part in node, f"no node {part!r} on the way to {path!r}; have {sorted(node)}"
        node = node[part]
    return node


def _matrix(node) -> np.ndarray:
    if node.transform is None:
        return np.eye(4)
    return np.array(umsgpack.unpackb(node.transform)["matrix"], dtype=float).reshape(4, 4).T


def _world(window: OfflineWindow, path: str) -> np.ndarray:
    """Product of the recorded transforms from the root to ``path``."""
    T = np.eye(4)
    node = window.tree
    for part in [p for p in path.split("/") if p]:
        node = node[part]
        T = T @ _matrix(node)
    return T


def _properties(window: OfflineWindow, path: str) -> dict:
    return {
        d["property"]: d["value"]
        for d in (umsgpack.unpackb(p) for p in _node(window, path).properties)
    }


def _view(robot, obstacles=(), markers=None, **kwargs) -> tuple[SceneView, OfflineWindow]:
    vis = offline_visualizer()
    return SceneView(vis, robot, obstacles, markers, **kwargs), vis.window


# ---------------------------------------------------------------- placements
@pytest.mark.parametrize("robot_name", ["paper", "tiago"])
def test_visual_world_transform_is_oMf_times_origin(robot_name, paper_robot, tiago, rng):
    """Every visual element is drawn at oMf[link] @ origin (@ R_x(pi/2) for a cylinder)."""
    robot = paper_robot if robot_name == "paper" else tiago
    view, window = _view(robot)
    shift = _matrix(_node(window, "/meshcat/wmm"))
    data = robot.model.createData()
    checked = 0
    for _ in range(3):
        q = robot.random_configuration(rng)
        wheels = rng.uniform(-np.pi, np.pi, 2)
        view.display(q, wheels)
        pin.framesForwardKinematics(robot.model, data, robot.full_configuration(q, wheels))
        for link in view.links:
            oMf = data.oMf[robot.model.getFrameId(link)].homogeneous
            for i, shape in enumerate(robot.urdf.shapes(link, collision=False)):
                expected = oMf @ shape.origin
                if shape.kind == "cylinder":
                    expected = expected @ CYLINDER_Y_TO_Z
                drawn = np.linalg.inv(shift) @ _world(
                    window, f"/meshcat/wmm/robot/{link}/visual_{i}"
                )
                assert_close(drawn, expected, atol=1e-12, what=f"{robot_name} {link} visual {i}")
                checked += 1
    assert checked >= 3 * (8 if robot_name == "paper" else 28)


def test_display_sends_only_what_moved(paper_robot):
    view, _ = _view(paper_robot, q=Q_PAPER)
    assert view.display(Q_PAPER) == 0
    q = Q_PAPER.copy()
    q[5] += 0.1  # joint 3: link_3 and ee_link move relative to the platform
    assert view.display(q) == 2
    q[:3] += [0.5, -0.2, 0.3]  # the platform: one transform, the links ride on it
    assert view.display(q) == 1
    q[3] += 0.2  # joint 1: link_1, link_2, link_3, ee_link
    assert view.display(q) == 4


def test_view_does_not_touch_the_robots_data(paper_robot):
    """A simulation's FK state survives a display (the view has its own pin.Data)."""
    paper_robot.forward_kinematics(Q_PAPER)
    before = paper_robot.data.oMf[paper_robot.ee_frame_id].homogeneous.copy()
    view, _ = _view(paper_robot, q=Q_PAPER)
    view.display(Q_PAPER + 0.3)
    assert_close(paper_robot.data.oMf[paper_robot.ee_frame_id].homogeneous, before, atol=0.0)


def test_obstacles_are_drawn_where_they_are(paper_robot):
    obstacles = [
        *PAPER_OBSTACLES,
        Sphere((1.0, 2.0, 0.5), 0.4),
        Box((3.0, -2.0, 0.5), (1.0, 2.0, 1.0), 0.3),
    ]
    _, window = _view(paper_robot, obstacles)
    shift = _matrix(_node(window, "/meshcat/wmm"))
    for i, o in enumerate(obstacles):
        T = np.linalg.inv(shift) @ _world(window, f"/meshcat/wmm/obstacles/{i}")
        kind = obstacle_kind(o)
        centre = {
            "cylinder": lambda o: [o.x, o.y, o.z_min + o.height / 2],
            "sphere": lambda o: o.center,
            "box": lambda o: o.center,
        }[kind](o)
        assert_close(T[:3, 3], np.asarray(centre, float), atol=1e-12, what=f"obstacle {i}")
        if kind == "cylinder":  # three.js cylinders stand on y: turned onto z
            assert_close(T[:3, 1], [0.0, 0.0, 1.0], atol=1e-12)
        if kind == "box":
            assert_close(T[:3, 0], [math.cos(0.3), math.sin(0.3), 0.0], atol=1e-12)
    assert_close(obstacle_bounds(PAPER_OBSTACLES[1]), [[-6.0, 4.0, 0.0], [0.0, 10.0, 2.0]])


def _coloured_dae(path) -> str:
    """A Collada box whose material is (0.8, 0.1, 0.2)."""
    import trimesh

    text = trimesh.exchange.dae.export_collada(trimesh.creation.box((1.0, 2.0, 3.0))).decode()
    i, j = text.index("<diffuse>"), text.index("</diffuse>")
    path.write_text(text[:i] + "<diffuse><color>0.8 0.1 0.2 1.0</color>" + text[j:])
    return str(path)


def test_meshes_load_once_with_colour(tiago, tmp_path):
    stl = tiago.urdf.shapes("base_link", collision=False)[0]
    a = load_mesh(stl.mesh, stl.size)
    assert load_mesh(stl.mesh, stl.size) is a  # cached: each file is read once
    assert a.vertices.dtype == np.float32 and a.faces.max() < len(a.vertices)
    assert not a.vertices.flags.writeable
    dae = tiago.urdf.shapes("arm_5_link", collision=True)[0].mesh
    assert dae.endswith(".dae")
    assert len(load_mesh(dae).faces) == 100  # Collada (pycollada) loads too
    box = load_mesh(_coloured_dae(tmp_path / "box.dae"))
    assert_close(box.rgba, [0.8, 0.1, 0.2, 1.0], atol=0.003)  # the material's colour
    assert_close(box.bounds, [[-0.5, -1.0, -1.5], [0.5, 1.0, 1.5]], atol=1e-6)
    assert load_mesh(stl.mesh, (2.0, 2.0, 2.0)).bounds[1, 2] == pytest.approx(
        2 * a.bounds[1, 2], rel=1e-6
    )


# ---------------------------------------------------------------- camera
def test_frame_box_shows_every_corner_and_is_tight():
    bounds = np.array([[-6.0, -6.0, 0.0], [19.0, 14.0, 2.0]])
    for az, el, aspect in [(-90.0, 55.0, 1.6), (-135.0, 30.0, 1.0), (20.0, 80.0, 2.0)]:
        cam = frame_box(bounds, azimuth=az, elevation=el, aspect=aspect, margin=1.08)
        w, h = round(800 * aspect), 800
        uv, depth = cam.project(box_corners(bounds), w, h)
        assert np.all(depth > cam.near) and np.all(depth < cam.far)
        assert np.all(uv >= 0.0) and np.all(uv[:, 0] <= w) and np.all(uv[:, 1] <= h)
        # tight: the image of the box nearly fills the view on one axis, centred on both
        # (the margin scales the distance: in perspective the image shrinks by about 1/margin)
        ndc = np.column_stack([uv[:, 0] / w * 2 - 1, 1 - uv[:, 1] / h * 2])
        fill = max(np.ptp(ndc[:, 0]), np.ptp(ndc[:, 1])) / 2
        assert 0.85 < fill < 1.0, (az, el, fill)
        assert abs(ndc[:, 0].max() + ndc[:, 0].min()) < 0.01
        assert abs(ndc[:, 1].max() + ndc[:, 1].min()) < 0.01
        assert cam.eye[2] > bounds[1, 2]  # above the scene, z up


def test_camera_projection_conventions():
    cam = Camera(target=[1.0, 2.0, 0.0], eye=[1.0, -8.0, 6.0], fov=50.0)
    uv, depth = cam.project(
        np.array([[1.0, 2.0, 0.0], [2.0, 2.0, 0.0], [1.0, 2.0, 1.0]]), 1280, 800
    )
    assert_close(uv[0], [640.0, 400.0], atol=1e-9)  # target in the middle
    assert uv[1, 0] > 640.0  # +x to the right (seen from the south)
    assert uv[2, 1] < 400.0  # +z up the screen
    assert depth[0] == pytest.approx(cam.distance)


def test_scene_camera_is_sent_to_meshcat(paper_robot):
    """The scene is shifted by -target and the camera placed at eye - target in meshcat's
    y-up camera frame: (x, y, z) -> (x, z, -y)."""
    view, window = _view(paper_robot, PAPER_OBSTACLES, q=Q_PAPER)
    cam = view.camera
    assert_close(_matrix(_node(window, "/meshcat/wmm"))[:3, 3], -cam.target, atol=1e-12)
    props = _properties(window, "/Cameras/default/rotated/<object>")
    x, y, z = cam.eye - cam.target
    assert_close(props["position"], [x, z, -y], atol=1e-12)
    assert props["fov"] == cam.fov and props["far"] > cam.distance
    # the scene camera frames all four obstacles and the robot
    lo, hi = view.bounds
    assert lo[0] <= -6.0 and hi[0] >= 19.0 and lo[1] <= -5.0 and hi[1] >= 13.0
    assert _properties(window, "/Grid")["visible"] is False  # meshcat's grid is replaced


def test_robot_camera_is_close(paper_robot):
    view, _ = _view(paper_robot, PAPER_OBSTACLES, q=Q_PAPER, camera="robot")
    assert view.camera.distance < 5.0
    assert np.linalg.norm(view.camera.target[:2] - Q_PAPER[:2]) < 1.0
    assert view.set_camera("scene").distance > 15.0


# ---------------------------------------------------------------- recorded view
def _run(paper_robot):
    from wmm.control import LinearReference
    from wmm.params import SimParams
    from wmm.sim import Simulator

    X0 = paper_robot.task_position(Q_PAPER)
    X1 = X0 + np.array([0.4, 0.8, 0.1, 0.4, 0.8])
    sim = Simulator(paper_robot, params=SimParams(duration=2.0))
    return sim.run(LinearReference(X0, X1, speed=0.8, ramp=0.5), Q_PAPER)


@pytest.fixture(scope="module")
def short_run(paper_robot):
    return _run(paper_robot)


def test_recording_frames_are_uniform_and_capped(short_run):
    rec = Recording.from_trajectory(short_run)
    idx, fps = rec.frames(fps=30.0, max_frames=1200)
    assert len(idx) == 61 and fps == pytest.approx(30.0)
    assert idx[0] == 0 and idx[-1] == len(rec.t) - 1
    assert_close(np.diff(rec.t[idx]), np.full(60, 1 / 30), atol=1.01e-3)  # nearest 1 kHz sample
    idx, fps = rec.frames(fps=30.0, max_frames=25)
    assert len(idx) == 25 and fps == pytest.approx(24 / 2.0)


def test_recording_from_arrays_matches_trajectory_and_validates(short_run):
    a = Recording.from_trajectory(short_run)
    b = Recording.from_arrays(short_run.t, short_run.q, short_run.X, short_run.X_d)
    assert_close(a.q, b.q, atol=0.0)
    assert_close(b.markers().platform_path, short_run.X[:, 3:5], atol=0.0)
    q = np.array(short_run.q)
    q[-1] = np.nan  # a diverged run's last row
    assert len(Recording.from_arrays(short_run.t, q).t) == len(short_run.t) - 1
    with pytest.raises(ViewerError, match=r"q has 3 rows but t has 2"):
        Recording.from_arrays([0.0, 1.0], np.zeros((3, 6)))
    with pytest.raises(ViewerError, match=r"t must not decrease: t\[2\] = 0.5 < t\[1\] = 1.0"):
        Recording.from_arrays([0.0, 1.0, 0.5], np.zeros((3, 6)))
    with pytest.raises(ViewerError, match=r"X must have shape \(N, 5\)"):
        Recording.from_arrays([0.0, 1.0], np.zeros((2, 6)), X=np.zeros((2, 3)))


def test_animation_tracks_follow_the_run(paper_robot, short_run):
    view, _ = _view(paper_robot, q=short_run.q[0])
    rec = Recording.from_trajectory(short_run)
    idx, fps = rec.frames(fps=10.0)
    anim = view.animation(rec.t[idx], rec.q[idx], fps=fps)
    clips = {p.lower(): c for p, c in anim.clips.items()}
    # the platform and the moving arm links have tracks; the caster (fixed) has none
    assert "/meshcat/wmm/robot" in clips and "/meshcat/wmm/robot/link_3" in clips
    assert "/meshcat/wmm/robot/caster_link" not in clips
    k = len(idx) // 2
    expected = view.placements(rec.q[idx[k]])
    track = clips["/meshcat/wmm/robot"].tracks
    assert track["position"].frames[k] == k
    assert_close(track["position"].values[k], expected["robot"][:3, 3], atol=1e-12)
    x, y, z, w = track["quaternion"].values[k]
    R = pin.Quaternion(w, x, y, z).toRotationMatrix()
    assert_close(R, expected["robot"][:3, :3], atol=1e-12)
    quats = np.array(track["quaternion"].values)
    assert np.all(np.sum(quats[1:] * quats[:-1], axis=1) > 0)  # no sign flips between frames


def test_platform_targets_appear_at_their_time(paper_robot, short_run):
    markers = Markers(platform_targets=[[0.0, -1.0, -3.0], [1.0, 0.0, -2.0]])  # (t, x, y)
    view, _ = _view(paper_robot, markers=markers, q=short_run.q[0])
    rec = Recording.from_trajectory(short_run)
    idx, fps = rec.frames(fps=10.0)
    anim = view.animation(rec.t[idx], rec.q[idx], ee_desired=rec.X_d[idx, :3], fps=fps)
    clips = {p.lower(): c for p, c in anim.clips.items()}
    assert "/meshcat/wmm/markers/platform_targets/0" not in clips  # set at t = 0: always shown
    track = clips["/meshcat/wmm/markers/platform_targets/1"].tracks["visible"]
    assert track.frames == [0, 10] and track.values == [False, True]  # from t = 1 s, at 10 fps
    desired = clips["/meshcat/wmm/markers/ee_desired"].tracks["position"]
    assert_close(desired.values[-1], rec.X_d[idx[-1], :3], atol=1e-12)


def test_long_paths_are_thinned(paper_robot):
    from wmm.viz.scene import MAX_PATH_POINTS

    path = np.column_stack([np.linspace(0, 10, 100001), np.zeros(100001), np.ones(100001)])
    _, window = _view(paper_robot, markers=Markers(ee_path=path))
    obj = umsgpack.unpackb(_node(window, "/meshcat/wmm/paths/ee").object)["object"]
    pos = obj["geometries"][0]["data"]["attributes"]["position"]
    xyz = np.frombuffer(pos["array"].data, dtype=np.float32).reshape(-1, 3)
    assert len(xyz) == MAX_PATH_POINTS
    assert_close(xyz[[0, -1]], path[[0, -1]], atol=1e-6)


def test_recorded_page_is_self_contained(paper_robot, short_run):
    markers = Markers(
        ee_target=[6.5, 14.0, 1.0], platform_targets=[[0.5, -1.0, -3.0], [1.5, 0.0, -2.0]]
    )
    page = scene_html(paper_robot, short_run, PAPER_OBSTACLES, markers, play=False)
    assert network_urls(page) == []
    assert "<script src" not in page and "<link" not in page
    commands = page.split("var viewer = new MeshCat.Viewer", 1)[1]
    assert "connect(" not in commands  # no websocket: the page needs no server
    assert commands.count("data:application/octet-binary;base64,") > 30
    assert "<title>wmm: wmm</title>" in page
    assert 0.5e6 < len(page) < 5e6


def test_offline_page_equals_meshcats_static_html(paper_robot):
    """OfflineWindow gives byte for byte what a live meshcat server returns."""
    from wmm.viz.live import _Window
    from wmm.viz.server import start_server

    server = start_server()
    try:
        live = _Window(server, timeout=10.0)

        class Both:  # one set of commands (same UUIDs) to both windows
            def __init__(self):
                self.offline = OfflineWindow()

            def send(self, command):
                self.offline.send(command)
                live.send(command)

        both = Both()
        SceneView(offline_visualizer(both), paper_robot, PAPER_OBSTACLES[:2], q=Q_PAPER)
        assert both.offline.get_scene() == live.get_scene()
        live.close()
    finally:
        server.stop()


# ---------------------------------------------------------------- files
def test_write_html_is_atomic(tmp_path, paper_robot, monkeypatch):
    target = tmp_path / "run.html"
    target.write_text("old")
    target.chmod(0o640)
    path = write_html(target, paper_robot, None, PAPER_OBSTACLES[:1], q=Q_PAPER)
    assert path == target and "MeshCat.Viewer" in target.read_text()
    assert target.stat().st_mode & 0o777 == 0o640  # the replaced file's permissions are kept

    def interrupted(src, dst, **dir_fds):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(target, "new")
    assert "MeshCat.Viewer" in target.read_text()  # the old file, whole
    assert [p.name for p in tmp_path.iterdir()] == ["run.html"]  # no temporary left


def test_atomic_write_errors_name_the_path(tmp_path):
    missing = tmp_path / "no" / "such" / "run.html"
    with pytest.raises(OutputError, match=r"cannot write .*run.html: the folder .* does not exist"):
        atomic_write_text(missing, "x")
    with pytest.raises(OutputError, match="it is a folder"):
        atomic_write_text(tmp_path, "x")


# ---------------------------------------------------------------- errors
def test_markers_validate():
    with pytest.raises(ViewerError, match=r"Markers.ee_target must have shape \(3,\)"):
        Markers(ee_target=[1.0, 2.0])
    with pytest.raises(
        ViewerError, match=r"Markers.desired_path must have shape \(n, 3\) with n >= 2"
    ):
        Markers(desired_path=[[0.0, 0.0, 0.0]])
    with pytest.raises(
        ViewerError, match=r"Markers.ee_path has a non-finite entry at index \(1, 2\)"
    ):
        Markers(ee_path=[[0, 0, 0], [1, 1, np.nan]])
    m = Markers(platform_targets=[[1.0, 2.0, 3.0]])  # (t, x, y)
    assert_close(m.target_points, [[2.0, 3.0]])
    assert_close(m.target_times, [1.0])
    assert Markers(platform_targets=[[2.0, 3.0]]).target_times is None
    merged = m.merged(Markers(ee_target=[0.0, 0.0, 1.0]))
    assert merged.ee_target is not None and merged.platform_targets is not None


def test_unknown_obstacle_lists_the_kinds(paper_robot):
    class Cone:
        apex = (0.0, 0.0, 1.0)

    with pytest.raises(
        ViewerError, match=r"cannot draw obstacle .*Cone.*a cylinder \(x, y, radius"
    ):
        _view(paper_robot, [Cone()])


def test_missing_mesh_names_the_link(paper_robot, monkeypatch):
    from wmm.model.urdf_info import Shape

    shape = Shape("arm_9_link", "mesh", (1.0, 1.0, 1.0), np.eye(4), mesh="/no/such/arm.stl")
    from wmm.viz.geometry import shape_drawable

    with pytest.raises(
        ViewerError, match=r"link 'arm_9_link': mesh file not found: /no/such/arm.stl"
    ):
        shape_drawable(shape)


def test_bad_arguments_are_viewer_errors(paper_robot):
    with pytest.raises(ViewerError, match=r"unknown camera 'top'; cameras are 'scene', 'robot'"):
        _view(paper_robot, camera="top")
    with pytest.raises(ViewerError, match=r"viewer configuration: .*q"):
        _view(paper_robot, q=np.zeros(4))
    with pytest.raises(ViewerError, match=r"elevation must be in \(0, 90\)"):
        frame_box(np.array([[0, 0, 0], [1, 1, 1]]), elevation=90.0)
    with pytest.raises(ViewerError, match="straight above"):
        Camera(target=[0, 0, 0], eye=[0, 0, 5])
    with pytest.raises(ViewerError, match="offline meshcat window has no server"):
        offline_visualizer().open()


def test_only_viz_imports_meshcat(repo):
    """Layering: nothing but wmm.viz imports meshcat."""
    offenders = [
        str(p.relative_to(repo))
        for p in (repo / "wmm").rglob("*.py")
        if "viz" not in p.relative_to(repo / "wmm").parts
        and any(
            line.strip().startswith(("import meshcat", "from meshcat"))
            for line in p.read_text().splitlines()
        )
    ]
    assert offenders == []


def test_public_names():
    import wmm.viz as viz

    assert set(viz.__all__) <= set(dir(viz))
    assert wmm.ViewerError is ViewerError
