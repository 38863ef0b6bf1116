r"""The meshcat scene of a wmm run: robot, obstacles, targets, paths, camera.

:class:`SceneView` draws into any ``meshcat.Visualizer``: a live one
(:class:`~wmm.viz.live.LiveViewer`) or one on an
:class:`~wmm.viz.recorder.OfflineWindow` (:mod:`wmm.viz.export`). Its tree,
under the visualizer's root ``/meshcat``::

    wmm/                       translation -c (see "Camera" below)
      robot/                   oMf of the URDF root link (the platform frame)
        <link>/                oMf[root]^-1 oMf[link], for every link with visuals
          visual_<i>           the element, posed by its URDF origin
        beacon                 ring on the ground around P_c
      obstacles/<i>
      markers/ee_target, markers/ee_desired, markers/platform_targets/<k>
      paths/desired, paths/ee, paths/platform
      ground/grid, ground/axes

So a visual element is drawn at ``oMf[link] @ origin`` (@ ``R_x(pi/2)`` for a
cylinder, :mod:`wmm.viz.geometry`); the link placements come from Pinocchio's
forward kinematics (``framesForwardKinematics``) on a ``Data`` of the view's
own, so drawing never disturbs the robot's ``data`` that a simulation uses.
Links are placed relative to the platform so that a fixed or unmoved link is
never sent again (:meth:`SceneView.display` sends only what changed).

Camera: meshcat 0.3.2 orbits its camera about the viewer's origin and has no
command to move that centre (three.js's ``lookAt`` takes world coordinates
while meshcat's ``OrbitControls`` work in the camera's parent frame, so moving
``/Cameras/default`` does not move the point looked at). The view therefore
moves the scene instead: ``wmm/`` is translated by ``-c``, ``c`` the camera
target, and the camera is placed at ``eye - c`` (``/Cameras/default/rotated``
turns three.js's y-up into z-up: a world offset ``(x, y, z)`` is
``(x, z, -y)`` there). meshcat's own 20 m grid and axes, drawn about the
viewer's origin, are hidden; ``ground/`` redraws them in world coordinates.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation, AnimationClip, AnimationTrack

from ..errors import ViewerError
from . import colors
from .camera import Camera, frame_box
from .geometry import CYLINDER_Y_TO_Z, obstacle_bounds, obstacle_drawable, shape_drawable
from .markers import Markers

__all__ = ["CAMERA_PRESETS", "MAX_PATH_POINTS", "ROOT", "SceneView", "robot_bounds"]

#: Name of the view's subtree under meshcat's root ``/meshcat``.
ROOT = "wmm"
#: ``"scene"``: frame obstacles, markers and robot; ``"robot"``: a close view
#: of the robot at its first configuration.
CAMERA_PRESETS = ("scene", "robot")
#: Smallest change [m, or rotation-matrix entry] of a placement worth sending.
_SEND_TOL = 1e-9
#: Height [m] of ground-level lines and discs above z = 0 (above the grid lines).
_GROUND_Z = 0.01
#: Most points of a drawn path: a 100 s run recorded at 1 kHz is drawn through
#: every 25th sample (a 1 px line shows no more; the page stays small).
MAX_PATH_POINTS = 4000


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _line(points: np.ndarray, rgba) -> mg.Line:
    pos = np.ascontiguousarray(np.asarray(points, dtype=np.float32).T)
    return mg.Line(mg.PointsGeometry(pos), colors.line_material(rgba))


def _disc(radius: float, rgba) -> tuple[mg.Mesh, np.ndarray]:
    return mg.Mesh(mg.Cylinder(0.01, radius), colors.surface_material(rgba)), CYLINDER_Y_TO_Z


def _root_link(model: pin.Model) -> int:
    for i, f in enumerate(model.frames):
        if f.parentJoint == 1 and f.type == pin.BODY:
            return i
    raise ViewerError("the robot model has no body frame on its root joint")  # pragma: no cover


def robot_bounds(robot, q, wheel_angles=None, pad: float = 0.4) -> np.ndarray:
    """(2, 3) box around the robot's link origins at ``q``, grown by ``pad`` [m]."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full_configuration(q, wheel_angles))
    p = np.array([data.oMf[i].translation for i in range(1, robot.model.nframes)])
    lo, hi = p.min(axis=0) - pad, p.max(axis=0) + pad
    lo[2] = min(lo[2], 0.0)
    return np.array([lo, hi])


class SceneView:
    """A wmm scene drawn in a meshcat visualizer (module docstring for the tree).

    Args:
        vis: the meshcat visualizer to draw into (live or offline).
        robot: the :class:`wmm.Robot`; its URDF's *visual* elements are drawn.
        obstacles: obstacles, read by their fields (:mod:`wmm.viz.geometry`).
        markers: targets and paths (:class:`Markers`), or ``None``.
        q: (nq,) first configuration; default the robot's neutral one.
        wheel_angles: (2,) wheel angles [rad] for ``q``, or ``None`` (zero).
        camera: ``"scene"``, ``"robot"`` (:data:`CAMERA_PRESETS`) or a :class:`Camera`.
        beacon: draw the ring around the platform (docs/viewer.md says why).
        aspect: width / height of the view that the camera frames [-].

    Raises:
        ViewerError: a visual element or obstacle cannot be drawn, or a bad argument.
    """

    def __init__(
        self,
        vis: meshcat.Visualizer,
        robot,
        obstacles: Iterable = (),
        markers: Markers | None = None,
        *,
        q: np.ndarray | None = None,
        wheel_angles: np.ndarray | None = None,
        camera: str | Camera = "scene",
        beacon: bool = True,
        aspect: float = 1.6,
    ) -> None:
        self.vis = vis
        self.robot = robot
        self.obstacles = tuple(obstacles)
        self.markers = markers if markers is not None else Markers()
        self._data = robot.model.createData()
        self._root_frame = _root_link(robot.model)
        self.root = vis[ROOT]
        self.q0 = self._check_q(robot.neutral_configuration() if q is None else q)
        self.wheel_angles0 = None if wheel_angles is None else np.array(wheel_angles, dtype=float)
        self._sent: dict[str, np.ndarray] = {}

        self.bounds = self._scene_bounds()
        self.extent = float(np.linalg.norm(self.bounds[1] - self.bounds[0]))
        self.beacon_radius = max(0.6, 0.025 * self.extent) if beacon else 0.0

        # Which links have visuals, their frames and their handles.
        self.links: dict[str, int] = {}
        for link in robot.urdf.link_names:
            if robot.urdf.shapes(link, collision=False):
                if not robot.model.existFrame(
                    link, pin.BODY
                ):  # pragma: no cover - URDF links are frames
                    raise ViewerError(f"link {link!r} has visuals but no Pinocchio frame")
                self.links[link] = robot.model.getFrameId(link, pin.BODY)
        self._robot_handle = self.root["robot"]
        self._link_handles = {link: self._robot_handle[link] for link in self.links}

        self._draw_settings()
        self._draw_robot()
        self._draw_obstacles()
        self._draw_ground()
        self.set_markers(self.markers)
        self.display(self.q0, self.wheel_angles0)
        self.camera = self.set_camera(camera, aspect=aspect)

    # ------------------------------------------------------------ building
    def _check_q(self, q) -> np.ndarray:
        try:
            return self.robot.check_q(q)
        except Exception as exc:  # ConfigurationError: say it is the viewer's input
            raise ViewerError(f"viewer configuration: {exc}") from exc

    def _scene_bounds(self) -> np.ndarray:
        boxes = [robot_bounds(self.robot, self.q0, self.wheel_angles0)]
        boxes += [obstacle_bounds(o) for o in self.obstacles]
        pts = self.markers.points()
        if len(pts):
            boxes.append(np.array([pts.min(axis=0), pts.max(axis=0)]))
        lo = np.min([b[0] for b in boxes], axis=0)
        hi = np.max([b[1] for b in boxes], axis=0)
        lo[2] = min(lo[2], 0.0)
        return np.array([lo, hi])

    def _draw_settings(self) -> None:
        v = self.vis
        v["/Background"].set_property("top_color", list(colors.BACKGROUND_TOP))
        v["/Background"].set_property("bottom_color", list(colors.BACKGROUND_BOTTOM))
        v["/Grid"].set_property("visible", False)
        v["/Axes"].set_property("visible", False)

    def _draw_robot(self) -> None:
        for link, handle in self._link_handles.items():
            for i, shape in enumerate(self.robot.urdf.shapes(link, collision=False)):
                d = shape_drawable(shape)
                node = handle[f"visual_{i}"]
                node.set_object(d.geometry, d.material)
                node.set_transform(d.pose)
        if self.beacon_radius > 0.0:
            pin.framesForwardKinematics(
                self.robot.model, self._data, self.robot.full_configuration(self.q0)
            )
            oMroot = self._data.oMf[self._root_frame]
            pc = oMroot.actInv(self._data.oMf[self.robot.platform_frame_id]).translation
            local_z = _GROUND_Z - oMroot.translation[2]
            disc, pose = _disc(self.beacon_radius, colors.BEACON)
            node = self._robot_handle["beacon"]
            node.set_object(disc)
            node.set_transform(_translation([pc[0], pc[1], local_z]) @ pose)

    def _draw_obstacles(self) -> None:
        group = self.root["obstacles"]
        for i, obstacle in enumerate(self.obstacles):
            d = obstacle_drawable(obstacle)
            group[str(i)].set_object(d.geometry, d.material)
            group[str(i)].set_transform(d.pose)

    def _draw_ground(self) -> None:
        lo, hi = self.bounds
        step = 1.0 if self.extent < 60.0 else 10.0 ** math.floor(math.log10(self.extent / 6.0))
        x0, x1 = step * math.floor(lo[0] / step), step * math.ceil(hi[0] / step)
        y0, y1 = step * math.floor(lo[1] / step), step * math.ceil(hi[1] / step)
        segments = []
        for x in np.arange(x0, x1 + 0.5 * step, step):
            segments += [[x, y0, 0.0], [x, y1, 0.0]]
        for y in np.arange(y0, y1 + 0.5 * step, step):
            segments += [[x0, y, 0.0], [x1, y, 0.0]]
        pos = np.ascontiguousarray(np.array(segments, dtype=np.float32).T)
        ground = self.root["ground"]
        ground["grid"].set_object(
            mg.LineSegments(mg.PointsGeometry(pos), colors.line_material(colors.GRID))
        )
        ground["axes"].set_object(mg.triad(1.0))

    def set_markers(self, markers: Markers | None) -> None:
        """Replace the targets and paths with ``markers`` (``None``: remove them)."""
        self.markers = markers if markers is not None else Markers()
        self.root["markers"].delete()
        self.root["paths"].delete()
        m = self.markers
        size = max(0.08, 0.006 * self.extent)  # [m] marker radius, readable at scene scale
        if m.ee_target is not None:
            node = self.root["markers"]["ee_target"]
            node.set_object(mg.Sphere(size), colors.surface_material(colors.EE_TARGET))
            node.set_transform(_translation(m.ee_target))
        if m.target_points is not None:
            group = self.root["markers"]["platform_targets"]
            for k, (x, y) in enumerate(m.target_points):
                disc, pose = _disc(size * 1.5, colors.PLATFORM_TARGET)
                group[str(k)].set_object(disc)
                group[str(k)].set_transform(_translation([x, y, _GROUND_Z]) @ pose)
        paths = self.root["paths"]
        for name, path, rgba in (
            ("desired", m.desired_path, colors.DESIRED_PATH),
            ("ee", m.ee_path, colors.EE_PATH),
            ("platform", m.platform_path, colors.PLATFORM_PATH),
        ):
            if path is not None:
                self.set_path(name, path, rgba, paths)

    def set_path(self, name: str, points: np.ndarray, rgba, group=None) -> None:
        """Draw (or redraw) the line ``paths/<name>`` through ``points`` (N, 2 or 3) [m].

        (N, 2) points are drawn just above the ground. Paths longer than
        :data:`MAX_PATH_POINTS` are drawn through evenly spaced samples (the
        first and the last kept).
        """
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] not in (2, 3) or len(p) < 2:
            raise ViewerError(
                f"path {name!r} must have shape (N, 2) or (N, 3), N >= 2, got {p.shape}"
            )
        if len(p) > MAX_PATH_POINTS:
            keep = np.linspace(0, len(p) - 1, MAX_PATH_POINTS).round().astype(int)
            p = p[np.unique(keep)]
        if p.shape[1] == 2:
            p = np.column_stack([p, np.full(len(p), 2.0 * _GROUND_Z)])
        (group if group is not None else self.root["paths"])[name].set_object(_line(p, rgba))

    # ------------------------------------------------------------ camera
    def camera_preset(self, name: str, aspect: float = 1.6) -> Camera:
        """The :class:`Camera` of a preset (:data:`CAMERA_PRESETS`)."""
        if name == "scene":
            return frame_box(self.bounds, aspect=aspect)
        if name == "robot":
            phi = float(self.q0[2])
            return frame_box(
                robot_bounds(self.robot, self.q0, self.wheel_angles0, pad=0.15),
                azimuth=math.degrees(phi) - 135.0,
                elevation=30.0,
                aspect=aspect,
                margin=1.05,
            )
        raise ViewerError(f"unknown camera {name!r}; cameras are 'scene', 'robot' or a Camera")

    def set_camera(self, camera: str | Camera, aspect: float = 1.6) -> Camera:
        """Point meshcat's camera: a preset name or a :class:`Camera`; returns the camera."""
        cam = camera if isinstance(camera, Camera) else self.camera_preset(camera, aspect)
        self.root.set_transform(_translation(-cam.target))
        x, y, z = (cam.eye - cam.target).tolist()
        node = self.vis["/Cameras/default/rotated/<object>"]
        node.set_property("position", [x, z, -y])
        node.set_property("fov", float(cam.fov))
        node.set_property("near", float(cam.near))
        node.set_property("far", float(cam.far))
        self.camera = cam
        return cam

    # ------------------------------------------------------------ placements
    @property
    def data(self) -> pin.Data:
        """The view's own Pinocchio ``Data``: frame placements of the last :meth:`placements`."""
        return self._data

    def placements(
        self, q: np.ndarray, wheel_angles: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """(4, 4) transform of every robot node at ``q``, keyed by its path under ``wmm/``.

        ``"robot"`` is the platform frame in the world; ``"robot/<link>"`` the link
        frame in the platform frame.
        """
        qf = self.robot.full_configuration(q, wheel_angles)
        pin.framesForwardKinematics(self.robot.model, self._data, qf)
        oMf = self._data.oMf
        oMroot = oMf[self._root_frame]
        out = {"robot": oMroot.homogeneous}
        for link, fid in self.links.items():
            out[f"robot/{link}"] = oMroot.actInv(oMf[fid]).homogeneous
        return out

    def link_transforms(
        self, q: np.ndarray, wheel_angles: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """(4, 4) world placement of every link with visuals at ``q`` (Pinocchio's ``oMf``)."""
        p = self.placements(q, wheel_angles)
        base = p["robot"]
        return {link: base @ p[f"robot/{link}"] for link in self.links}

    def display(self, q: np.ndarray, wheel_angles: np.ndarray | None = None) -> int:
        """Place the robot at ``q`` (nq,); send only the placements that changed.

        Returns:
            How many transforms were sent.
        """
        sent = 0
        for path, T in self.placements(q, wheel_angles).items():
            last = self._sent.get(path)
            if last is not None and np.max(np.abs(T - last)) <= _SEND_TOL:
                continue
            handle = self._robot_handle if path == "robot" else self._link_handles[path[6:]]
            handle.set_transform(T)
            self._sent[path] = T
            sent += 1
        return sent

    # ------------------------------------------------------------ animation
    def animation(
        self,
        t: np.ndarray,
        q: np.ndarray,
        wheel_angles: np.ndarray | None = None,
        ee_desired: np.ndarray | None = None,
        fps: float = 30.0,
    ) -> Animation:
        """A meshcat animation of the configurations ``q`` (K, nq) at the frame times ``t`` (K,).

        ``t`` must be uniform: frame k is at ``t[0] + k / fps`` [s]. Only nodes
        that move get a track. ``ee_desired`` (K, 3) adds the moving desired
        end-effector point; platform targets with times appear from their time on.
        """
        t = np.asarray(t, dtype=float)
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or len(q) != len(t) or len(t) < 1:
            raise ViewerError(f"animation needs q (K, nq) and t (K,), got {q.shape}, {t.shape}")
        frames = list(range(len(t)))
        per_frame = [
            self.placements(q[k], None if wheel_angles is None else wheel_angles[k]) for k in frames
        ]
        anim = Animation(default_framerate=fps)
        prefix = self.root.path
        for path in per_frame[0]:
            stack = np.array([p[path] for p in per_frame])
            if np.max(np.abs(stack - stack[0])) <= _SEND_TOL:
                continue
            positions = stack[:, :3, 3].tolist()
            quats = np.array([pin.Quaternion(R).coeffs() for R in stack[:, :3, :3]])  # x y z w
            flip = np.concatenate([[False], np.sum(quats[1:] * quats[:-1], axis=1) < 0.0])
            quats = quats * np.where(np.cumsum(flip) % 2 == 1, -1.0, 1.0)[:, None]
            anim.clips[prefix.append(path)] = AnimationClip(
                tracks={
                    "position": AnimationTrack("position", "vector3", list(frames), positions),
                    "quaternion": AnimationTrack(
                        "quaternion", "quaternion", list(frames), quats.tolist()
                    ),
                },
                fps=fps,
            )
        if ee_desired is not None:
            node = self.root["markers"]["ee_desired"]
            node.set_object(
                mg.Sphere(max(0.05, 0.004 * self.extent)),
                colors.surface_material(colors.EE_DESIRED),
            )
            node.set_transform(_translation(ee_desired[0]))
            anim.clips[node.path] = AnimationClip(
                tracks={
                    "position": AnimationTrack(
                        "position", "vector3", list(frames), np.asarray(ee_desired).tolist()
                    )
                },
                fps=fps,
            )
        times = self.markers.target_times
        if times is not None:
            group = self.root["markers"]["platform_targets"]
            for k, tk in enumerate(times):
                frame = math.ceil((tk - t[0]) * fps - 1e-9)
                if frame <= 0:
                    continue
                keys = [0, min(frame, frames[-1] + 1)]
                anim.clips[group[str(k)].path] = AnimationClip(
                    tracks={"visible": AnimationTrack("visible", "boolean", keys, [False, True])},
                    fps=fps,
                )
        return anim

    def __repr__(self) -> str:
        return (
            f"SceneView({self.robot.name!r}, {len(self.links)} links, "
            f"{len(self.obstacles)} obstacles, camera target {self.camera.target.round(2).tolist()})"
        )
