"""The recorded view: a run as a meshcat animation in one self-contained HTML file.

::

    from wmm.viz import write_html

    write_html("run.html", robot, traj, obstacles, Markers(ee_target=goal))

The page is meshcat's static page (its viewer inlined, every command a
``data:`` URI: it opens offline, from a file, in any WebGL browser), built in
this process by an :class:`~wmm.viz.recorder.OfflineWindow` -- no server, no
port. It holds the scene, the robot at the first sample, and an animation of
the run: frames at uniform times, at most ``fps`` per second of simulated time
and at most ``max_frames`` in all (a 100 s run at the defaults: 1200 frames,
12 per second), each the recorded sample nearest its time; the browser
interpolates between frames and plays in real time (meshcat's *Animations*
panel has play, pause, a time slider and the playback rate).

A run comes as a :class:`Recording`: from a :class:`wmm.sim.Trajectory`
(:meth:`Recording.from_trajectory`, or pass the trajectory itself), or from
plain arrays ``t, q, X, X_d`` (:meth:`Recording.from_arrays`), as a results
folder's CSV gives them back. ``X`` and ``X_d`` give the travelled and desired
paths when ``markers`` does not.
"""

from __future__ import annotations

import html as html_escape
import logging
import math
import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..atomic import atomic_write_text
from ..errors import ViewerError
from ..validation import FieldError, array, validated_dataclass
from .camera import Camera
from .markers import Markers
from .recorder import offline_visualizer
from .scene import SceneView

__all__ = ["DEFAULT_FPS", "DEFAULT_MAX_FRAMES", "Recording", "scene_html", "write_html"]

log = logging.getLogger(__name__)

#: Most animation frames per second of simulated time [Hz].
DEFAULT_FPS = 30.0
#: Most animation frames in one page (keeps a long run's page to a few MB).
DEFAULT_MAX_FRAMES = 1200


@validated_dataclass(ViewerError, eq=False)
class Recording:
    """A run to replay: samples of time and configuration, optional task positions.

    Attributes:
        t: (N,) time [s], non-decreasing.
        q: (N, nq) reduced configurations ``[x_c, y_c, phi, arm...]``.
        X: (N, 5) travelled task positions ``[x_e, y_e, z_e, x_c, y_c]`` [m], or ``None``.
        X_d: (N, 5) desired task positions [m], or ``None``.
        wheel_angles: (N, 2) ``[theta_r, theta_l]`` [rad], or ``None``.

    Rows whose ``t`` or ``q`` is not finite (the last sample of a diverged
    run) are dropped, with a log message. Arrays are read-only.

    Raises:
        ViewerError: wrong shapes, lengths that differ, decreasing time, or no finite row.
    """

    t: array(1)
    q: array(2)
    X: array(2, 5) = None
    X_d: array(2, 5) = None
    wheel_angles: array(2, 2) = None

    def __post_init__(self) -> None:
        t, q = self.t, self.q
        if t is None or q is None:
            raise FieldError("t" if t is None else "q", "is required")
        fields = {"X": self.X, "X_d": self.X_d, "wheel_angles": self.wheel_angles}
        n = len(t)
        for name, a in (("q", q), *fields.items()):
            if a is not None and len(a) != n:
                raise FieldError(name, f"has {len(a)} rows but t has {n}")
        keep = np.isfinite(t) & np.all(np.isfinite(q), axis=1)
        if not keep.any():
            raise FieldError("", "no sample has a finite time and configuration")
        if not keep.all():
            log.info("recording: dropping %d non-finite samples of %d", int((~keep).sum()), n)
        t = t[keep]
        if np.any(np.diff(t) < 0.0):
            k = int(np.argmax(np.diff(t) < 0.0))
            raise FieldError("t", f"must not decrease: t[{k + 1}] = {t[k + 1]} < t[{k}] = {t[k]}")
        values = {
            "t": t,
            "q": q[keep],
            **{k: None if a is None else a[keep] for k, a in fields.items()},
        }
        for name, a in values.items():
            if a is not None:
                a.setflags(write=False)
            object.__setattr__(self, name, a)

    @classmethod
    def from_arrays(cls, t, q, X=None, X_d=None, wheel_angles=None) -> Recording:
        """A recording from plain arrays (e.g. the columns of a run's CSV)."""
        return cls(t, q, X, X_d, wheel_angles)

    @classmethod
    def from_trajectory(cls, trajectory) -> Recording:
        """A recording of a :class:`wmm.sim.Trajectory` (read by its fields ``t, q, X, X_d, wheel_angles``)."""
        get = lambda name: getattr(trajectory, name, None)  # noqa: E731
        return cls(get("t"), get("q"), get("X"), get("X_d"), get("wheel_angles"))

    @property
    def duration(self) -> float:
        """[s] from the first to the last sample."""
        return float(self.t[-1] - self.t[0])

    def markers(self) -> Markers:
        """The travelled end-effector and platform paths and the desired path, from ``X`` and ``X_d``."""

        def path(a, cols):
            return None if a is None or len(a) < 2 else a[:, cols]

        return Markers(
            desired_path=path(self.X_d, slice(0, 3)),
            ee_path=path(self.X, slice(0, 3)),
            platform_path=path(self.X, slice(3, 5)),
        )

    def frames(
        self, fps: float = DEFAULT_FPS, max_frames: int = DEFAULT_MAX_FRAMES
    ) -> tuple[np.ndarray, float]:
        """Sample indices of uniform animation frames, and the frame rate [Hz].

        ``K = min(max_frames, ceil(duration fps) + 1)`` frames at
        ``t[0] + k duration / (K - 1)``, each the nearest sample; the rate
        ``(K - 1) / duration`` plays them in real time.
        """
        if not (fps > 0 and max_frames >= 1):
            raise ViewerError(f"need fps > 0 and max_frames >= 1, got {fps!r}, {max_frames!r}")
        d = self.duration
        if d <= 0.0 or len(self.t) == 1 or max_frames == 1:
            return np.array([0]), float(fps)
        k = int(min(max_frames, math.ceil(d * fps - 1e-9) + 1))
        k = max(k, 2)
        times = self.t[0] + d * np.arange(k) / (k - 1)
        right = np.clip(np.searchsorted(self.t, times), 1, len(self.t) - 1)
        left = right - 1
        nearest = np.where(times - self.t[left] <= self.t[right] - times, left, right)
        return nearest, (k - 1) / d


def _recording(run) -> Recording | None:
    if run is None or isinstance(run, Recording):
        return run
    return Recording.from_trajectory(run)


def scene_html(
    robot,
    run=None,
    obstacles: Iterable = (),
    markers: Markers | None = None,
    *,
    q: np.ndarray | None = None,
    camera: str | Camera = "scene",
    play: bool = True,
    fps: float = DEFAULT_FPS,
    max_frames: int = DEFAULT_MAX_FRAMES,
    beacon: bool = True,
    title: str | None = None,
) -> str:
    """The self-contained HTML page of a scene, animated if ``run`` is given.

    Args:
        robot: the :class:`wmm.Robot`.
        run: a :class:`Recording`, a :class:`wmm.sim.Trajectory`, or ``None`` (a still scene).
        obstacles: obstacles (read by their fields).
        markers: targets and paths; items it leaves ``None`` come from ``run``'s ``X``, ``X_d``.
        q: (nq,) configuration shown before the animation plays (and in a
            still scene); default the run's first sample, else the neutral one.
        camera: ``"scene"``, ``"robot"`` or a :class:`~wmm.viz.camera.Camera`.
        play: start the animation when the page opens.
        fps, max_frames: animation sampling (:meth:`Recording.frames`).
        beacon: draw the ring around the platform.
        title: the page title (default ``"wmm: <robot name>"``).

    Raises:
        ViewerError: bad input (naming it), or a mesh or obstacle that cannot be drawn.
    """
    rec = _recording(run)
    if rec is not None:
        markers = rec.markers().merged(markers)
    if q is None and rec is not None:
        q = rec.q[0]
    vis = offline_visualizer()
    w0 = None if rec is None or rec.wheel_angles is None else rec.wheel_angles[0]
    view = SceneView(
        vis, robot, obstacles, markers, q=q, wheel_angles=w0, camera=camera, beacon=beacon
    )
    if rec is not None and len(rec.t) > 1:
        idx, rate = rec.frames(fps, max_frames)
        anim = view.animation(
            rec.t[idx],
            rec.q[idx],
            None if rec.wheel_angles is None else rec.wheel_angles[idx],
            None if rec.X_d is None else rec.X_d[idx, :3],
            fps=rate,
        )
        vis.set_animation(anim, play=play, repetitions=1)
    page = vis.static_html()
    name = title if title is not None else f"wmm: {robot.name}"
    return page.replace("<title>MeshCat</title>", f"<title>{html_escape.escape(name)}</title>", 1)


def write_html(
    path: str | os.PathLike,
    robot,
    run=None,
    obstacles: Iterable = (),
    markers: Markers | None = None,
    **options,
) -> Path:
    """Write :func:`scene_html` to ``path`` atomically (:func:`wmm.atomic.atomic_write_text`:
    never through a symbolic link; resolve a file the user named with
    :func:`wmm.atomic.check_output_file` first); return the path.

    ``options`` are :func:`scene_html`'s keyword arguments.

    Raises:
        ViewerError: bad input; OutputError: ``path`` is a link, a folder, a device, or
            cannot be written (naming it).
    """
    page = scene_html(robot, run, obstacles, markers, **options)
    return atomic_write_text(path, page)
