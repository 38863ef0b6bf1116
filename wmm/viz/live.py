"""The live view: a meshcat server on 127.0.0.1 and a throttled ``display(q)``.

::

    from wmm.viz import LiveViewer

    with LiveViewer(robot, obstacles, markers, q=q0) as viewer:  # prints the URL
        traj = sim.run(reference, q0, callback=viewer.callback)

A simulation may call :meth:`LiveViewer.display` at every sample (1 kHz)
without waiting on the viewer:

* a call within ``1 / max_rate`` of the last frame only keeps a copy of ``q``
  (for :meth:`LiveViewer.flush`) and returns, in about a microsecond;
* a frame is handed to a background thread, which runs the forward kinematics
  and sends the link placements that changed (one ZeroMQ round trip each,
  ~0.25 ms); if it is still busy with the last frame, the newer one replaces
  the one waiting (counted in ``dropped``). The caller never waits on
  ZeroMQ, the server or a browser. An error in the thread is raised, as
  :class:`~wmm.errors.ViewerError`, by the next call.

The travelled end-effector and platform paths are collected at drawn frames
and redrawn every ``trail_period`` seconds.

Nothing blocks on a browser unless asked: ``wait=True`` (or :meth:`wait`)
waits for one to connect, ``open=True`` (or :meth:`open`) opens one.
"""

from __future__ import annotations

import threading
import time
import webbrowser
from collections.abc import Iterable

import meshcat
import numpy as np
import umsgpack
import zmq
from meshcat.visualizer import ViewerWindow

from ..errors import ViewerError
from . import colors
from .camera import Camera
from .markers import Markers
from .scene import SceneView
from .server import START_TIMEOUT, ServerProcess, start_server

__all__ = ["DEFAULT_MAX_RATE", "LiveViewer"]

#: Most frames drawn per wall-clock second [Hz].
DEFAULT_MAX_RATE = 30.0


class _Window(ViewerWindow):
    """meshcat's ``ViewerWindow`` on a :class:`ServerProcess`, with timeouts.

    meshcat's window waits forever for every reply; this one gives up after
    ``timeout`` seconds and raises :class:`ViewerError` (then reconnects, as a
    ZeroMQ REQ socket cannot send again before it has received).
    """

    def __init__(
        self, server: ServerProcess, timeout: float
    ) -> None:  # no super(): no server start
        self.server = server
        self.server_proc = server.proc
        self.zmq_url = server.zmq_url
        self.web_url = server.web_url
        self.timeout = float(timeout)
        self.zmq_socket = None
        self.lock = threading.RLock()  # one request at a time: REQ sockets are not thread-safe
        self.connect_zmq()

    def connect_zmq(self) -> None:
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
        sock = self.context.socket(zmq.REQ)
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.RCVTIMEO, int(self.timeout * 1000))
        sock.setsockopt(zmq.SNDTIMEO, int(self.timeout * 1000))
        sock.connect(self.zmq_url)
        self.zmq_socket = sock

    def _failure(self, what: str, exc: Exception, timeout: float) -> ViewerError:
        self.connect_zmq()
        if not self.server.running:
            why = f"the server exited (code {self.server.proc.returncode}); its log ends with:\n{self.server.log_tail()}"
        elif isinstance(exc, zmq.Again):
            why = f"no answer within {timeout:g} s"
        else:
            why = f"ZeroMQ error: {exc}"
        return ViewerError(f"meshcat server at {self.zmq_url}: {what}: {why}")

    def _request(self, frames: list[bytes], what: str) -> bytes:
        with self.lock:
            if self.zmq_socket is None:
                raise ViewerError(f"meshcat viewer at {self.web_url} is closed: cannot {what}")
            try:
                self.zmq_socket.send_multipart(frames)
                return self.zmq_socket.recv()
            except zmq.ZMQError as exc:
                raise self._failure(what, exc, self.timeout) from exc

    def send(self, command) -> None:
        data = command.lower()
        frames = [data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)]
        reply = self._request(frames, f"{data['type']} {data['path']}")
        if reply != b"ok":
            raise ViewerError(f"meshcat server rejected {data['type']} {data['path']}: {reply!r}")

    def get_scene(self) -> str:
        return self._request([b"get_scene"], "get_scene").decode("utf-8")

    def browsers(self) -> int:
        """How many browsers are connected (the server's ``websockets`` request)."""
        return int(self._request([b"websockets"], "count browsers"))

    def wait(self, timeout: float | None = None, poll: float = 0.1) -> None:
        deadline = None if timeout is None else time.monotonic() + float(timeout)
        while self.browsers() == 0:
            if deadline is not None and time.monotonic() >= deadline:
                raise ViewerError(f"no browser connected to {self.web_url} within {timeout:g} s")
            time.sleep(poll)

    def close(self) -> None:
        with self.lock:
            if self.zmq_socket is not None:
                self.zmq_socket.close(linger=0)
                self.zmq_socket = None


class LiveViewer:
    """A meshcat view of a robot that a simulation updates as it runs.

    Args:
        robot: the :class:`wmm.Robot`.
        obstacles: obstacles (read by their fields).
        markers: targets and paths to draw, or ``None``.
        q: (nq,) first configuration; default the neutral one.
        camera: ``"scene"``, ``"robot"`` or a :class:`~wmm.viz.camera.Camera`.
        port: web server port, or ``None`` for the first free one from 7000.
        zmq_port: ZeroMQ port, or ``None`` for the first free one from 6000.
        open: open the page in the default web browser.
        wait: block until a browser has connected: ``True`` without a time
            limit, a number: at most that many seconds.
        max_rate: most frames drawn per wall-clock second [Hz].
        trail: draw the travelled end-effector and platform paths.
        trail_period: [s] wall-clock time between redraws of the trail.
        background: draw frames in a background thread (module docstring);
            ``False`` draws them in the caller's thread.
        timeout: [s] to wait for each reply of the server (and for it to start:
            at least :data:`~wmm.viz.server.START_TIMEOUT`).
        quiet: do not print the URL.

    Attributes:
        frames: frames drawn.
        skipped: :meth:`display` calls within ``1 / max_rate`` of the last frame.
        dropped: frames replaced by a newer one before the thread drew them.

    Raises:
        ViewerError: the server cannot start (a port in use), does not answer,
            or no browser can be opened.
    """

    def __init__(
        self,
        robot,
        obstacles: Iterable = (),
        markers: Markers | None = None,
        *,
        q: np.ndarray | None = None,
        camera: str | Camera = "scene",
        port: int | None = None,
        zmq_port: int | None = None,
        open: bool = False,
        wait: bool | float = False,
        max_rate: float = DEFAULT_MAX_RATE,
        trail: bool = True,
        trail_period: float = 0.5,
        background: bool = True,
        timeout: float = 10.0,
        quiet: bool = False,
    ) -> None:
        if not max_rate > 0.0:
            raise ViewerError(f"max_rate must be > 0 Hz, got {max_rate!r}")
        self.robot = robot
        self.period = 1.0 / float(max_rate)
        self.trail = trail
        self.trail_period = float(trail_period)
        self.frames = self.skipped = self.dropped = 0
        self._last = -np.inf
        self._last_trail = -np.inf
        self._pending: tuple | None = None  # skipped by the throttle, for flush()
        self._slot: tuple | None = None  # handed to the thread, not drawn yet
        self._busy = False
        self._stop = False
        self._error: BaseException | None = None
        self._cond = threading.Condition()
        self._ee: list[np.ndarray] = []
        self._pc: list[np.ndarray] = []
        self._thread: threading.Thread | None = None
        self.server = start_server(port, zmq_port, timeout=max(timeout, START_TIMEOUT))
        try:
            self.window = _Window(self.server, timeout)
            self.vis = meshcat.Visualizer(window=self.window)
            self.scene = SceneView(self.vis, robot, obstacles, markers, q=q, camera=camera)
            if background:
                self._thread = threading.Thread(
                    target=self._run, name=f"wmm-viewer-{self.url}", daemon=True
                )
                self._thread.start()
            if not quiet:
                print(f"wmm: meshcat viewer at {self.url}", flush=True)
            if open:
                self.open()
            if wait is not False:
                self.wait(None if wait is True else float(wait))
        except BaseException:
            self.close()
            raise

    @property
    def url(self) -> str:
        """``http://127.0.0.1:<port>/static/``: the page to open in a browser."""
        return self.server.web_url

    def open(self) -> LiveViewer:
        """Open :attr:`url` in the default web browser.

        Raises:
            ViewerError: no web browser can be started (open the URL by hand).
        """
        try:
            ok = webbrowser.open(self.url, new=2)
        except webbrowser.Error as exc:
            ok, why = False, str(exc)
        else:
            why = "no runnable browser found"
        if not ok:
            raise ViewerError(f"cannot open a web browser ({why}); open {self.url} by hand")
        return self

    def wait(self, timeout: float | None = None) -> None:
        """Block until a browser is connected (at most ``timeout`` [s]; ``None``: no limit).

        Raises:
            ViewerError: none connected within ``timeout``, or the server failed.
        """
        self.window.wait(timeout)

    # ------------------------------------------------------------ frames
    def display(
        self, q: np.ndarray, wheel_angles: np.ndarray | None = None, *, force: bool = False
    ) -> bool:
        """Show the robot at ``q`` (nq,), at most ``max_rate`` times per second.

        Args:
            q: (nq,) configuration.
            wheel_angles: (2,) wheel angles [rad], or ``None``.
            force: draw even within ``1 / max_rate`` of the last frame.

        Returns:
            True if the frame was handed on to be drawn, False if it was only
            kept for :meth:`flush`.

        Raises:
            ViewerError: drawing an earlier frame failed (the server stopped, ...).
        """
        if self._error is not None:
            self._raise_error()
        now = time.monotonic()
        frame = (
            np.array(q, dtype=float),
            None if wheel_angles is None else np.array(wheel_angles, dtype=float),
        )
        if not force and now - self._last < self.period:
            self._pending = frame
            self.skipped += 1
            return False
        self._pending = None
        self._last = now
        if self._thread is None:
            self._draw(frame)
            return True
        with self._cond:
            if self._slot is not None:
                self.dropped += 1
            self._slot = frame
            self._cond.notify_all()
        return True

    def _draw(self, frame: tuple) -> None:
        q, wheel_angles = frame
        self.scene.display(q, wheel_angles)
        self.frames += 1
        if self.trail:
            data, robot = self.scene.data, self.robot
            self._ee.append(data.oMf[robot.ee_frame_id].translation.copy())
            self._pc.append(data.oMf[robot.platform_frame_id].translation.copy())
            now = time.monotonic()
            if now - self._last_trail >= self.trail_period:
                self._draw_trail()
                self._last_trail = now

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._slot is None and not self._stop:
                    self._cond.wait()
                if self._slot is None:  # stopping, nothing left to draw
                    return
                frame, self._slot, self._busy = self._slot, None, True
            try:
                self._draw(frame)
            except BaseException as exc:  # kept for the caller's thread
                self._error = exc
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()
                return
            with self._cond:
                self._busy = False
                self._cond.notify_all()

    def _raise_error(self) -> None:
        exc = self._error
        if isinstance(exc, ViewerError):
            raise ViewerError(str(exc)) from exc
        raise ViewerError(f"the viewer's drawing thread failed: {exc!r}") from exc

    def _draw_trail(self) -> None:
        if len(self._ee) >= 2:
            self.scene.set_path("trail_ee", np.array(self._ee), colors.EE_PATH)
            pc = np.array(self._pc)
            self.scene.set_path("trail_platform", pc[:, :2], colors.PLATFORM_PATH)

    def sync(self, timeout: float | None = None) -> None:
        """Wait until the background thread has drawn every frame handed to it.

        Raises:
            ViewerError: drawing failed, or not done within ``timeout`` [s].
        """
        if self._thread is not None:
            with self._cond:
                done = self._cond.wait_for(
                    lambda: (self._slot is None and not self._busy) or self._error is not None,
                    timeout,
                )
            if not done:
                raise ViewerError(f"the viewer did not draw its frames within {timeout:g} s")
        if self._error is not None:
            self._raise_error()

    def flush(self, timeout: float | None = None) -> None:
        """Draw the last configuration that :meth:`display` skipped and the trail; wait for both."""
        if self._pending is not None:
            q, w = self._pending
            self.display(q, w, force=True)
        self.sync(timeout)
        if self.trail:
            self._draw_trail()

    def callback(self, t: float, q: np.ndarray, v: np.ndarray, out=None) -> None:
        """A :class:`wmm.sim.Simulator` callback, ``(t, q, v, control_output)``: displays ``q``."""
        self.display(q)

    # ------------------------------------------------------------ scene
    def set_markers(self, markers: Markers | None) -> None:
        """Replace the drawn targets and paths."""
        self.scene.set_markers(markers)

    def set_camera(self, camera: str | Camera) -> Camera:
        """Point the camera: ``"scene"``, ``"robot"`` or a :class:`~wmm.viz.camera.Camera`."""
        return self.scene.set_camera(camera)

    def static_html(self) -> str:
        """The current scene as a self-contained page (meshcat's ``static_html``)."""
        self.sync()
        return self.vis.static_html()

    def reset_trail(self) -> None:
        """Forget the travelled paths collected so far."""
        self.sync()
        self._ee.clear()
        self._pc.clear()
        self.scene.root["paths"]["trail_ee"].delete()
        self.scene.root["paths"]["trail_platform"].delete()

    def close(self, timeout: float = 5.0) -> None:
        """Draw the last skipped frame, stop the thread and the server (the browser page stays)."""
        try:
            if self.server.running and self._error is None and hasattr(self, "scene"):
                self.flush(timeout)
        except ViewerError:
            pass
        finally:
            if self._thread is not None:
                with self._cond:
                    self._stop = True
                    self._cond.notify_all()
                self._thread.join(timeout)
            if hasattr(self, "window"):
                self.window.close()
            self.server.stop()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"LiveViewer({self.url}, {self.frames} frames drawn, {self.skipped} skipped, "
            f"{self.dropped} dropped)"
        )
