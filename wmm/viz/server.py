"""The meshcat server, bound to 127.0.0.1 only, in a subprocess.

meshcat 0.3.2's server (``meshcat.servers.zmqserver.ZMQWebSocketBridge``, which
``meshcat.Visualizer()`` starts) binds its ZeroMQ socket to
``tcp://127.0.0.1:<port>``, but starts its web server (tornado, which serves
the viewer page and the websocket a browser connects to) with
``app.listen(port)``, that is on **every network interface**, whatever its
``host`` argument says (``host`` only goes into the printed URLs). On a
machine with a network, anyone who can reach port 7000 could watch the scene.

:class:`LocalBridge` is meshcat's bridge with the one difference that its web
server listens on 127.0.0.1 as well; :func:`start_server` runs it
(:func:`main`) in a new Python process and reads the two URLs it prints, as
meshcat does. The server

* takes the first free ports from 7000 (web) and 6000 (ZeroMQ), as meshcat
  does, or exactly the ports asked for (and fails if they are taken);
* writes its log (meshcat prints a line per browser connection) to a file,
  not to a pipe that nobody reads (meshcat's own pipes can fill and stall it);
* exits when the process that started it is gone, so that a killed
  simulation leaves no server behind;
* answers one more request, ``websockets`` (how many browsers are connected),
  so that a client can wait for a browser with a time limit (meshcat's
  ``wait`` blocks the server's only socket until a browser comes).

Failures raise :class:`~wmm.errors.ViewerError` with the server's last log lines.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import os
import select
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, cast

from meshcat.servers.zmqserver import ZMQWebSocketBridge

from ..errors import ViewerError

__all__ = ["LOCALHOST", "START_TIMEOUT", "LocalBridge", "ServerProcess", "main", "start_server"]

#: The only address the viewer's servers listen on.
LOCALHOST = "127.0.0.1"
#: [s] the server gets to start (it imports wmm, Pinocchio and meshcat: ~0.8 s on an idle
#: core, 8 to 16 s measured on a loaded 2-core machine): an upper bound, not a wait.
START_TIMEOUT = 60.0
#: The server's command line program (``python -c _MAIN [options]``).
_MAIN = "import sys; from wmm.viz.server import main; sys.exit(main(sys.argv[1:]))"
#: [s] between checks that the parent process is still alive.
_PARENT_POLL = 1.0


class LocalBridge(ZMQWebSocketBridge):
    """meshcat's ZeroMQ-to-websocket bridge with its web server on 127.0.0.1 too.

    Args:
        port: web server port, or ``None`` for the first free one from 7000.
        zmq_port: ZeroMQ port, or ``None`` for the first free one from 6000.
    """

    def __init__(self, port: int | None = None, zmq_port: int | None = None) -> None:
        zmq_url = None if zmq_port is None else f"tcp://{LOCALHOST}:{int(zmq_port)}"
        super().__init__(zmq_url=zmq_url, host=LOCALHOST, port=port)

    def make_app(self):
        """meshcat's tornado application, whose ``listen`` binds 127.0.0.1 only."""
        app = super().make_app()
        listen_any = app.listen

        def listen_local(port, address=None, **kwargs):
            return listen_any(port, address=LOCALHOST, **kwargs)

        app.listen = listen_local
        return app

    def handle_zmq(self, frames):
        """meshcat's commands, plus ``websockets``: the number of connected browsers."""
        if frames and frames[0] == b"websockets":
            self.zmq_socket.send(str(len(self.websocket_pool)).encode("ascii"))
        else:
            super().handle_zmq(frames)


def main(argv: list[str] | None = None) -> int:
    """Run the server: print ``zmq_url=...`` and ``web_url=...``, then serve until stopped."""
    parser = argparse.ArgumentParser(
        prog="wmm.viz.server", description="meshcat's server on 127.0.0.1"
    )
    parser.add_argument(
        "--port",
        type=int,
        default=None,
        help="web server port (default: 7000 or the next free one)",
    )
    parser.add_argument(
        "--zmq-port",
        type=int,
        default=None,
        help="ZeroMQ port (default: 6000 or the next free one)",
    )
    parser.add_argument("--parent", type=int, default=None, help="exit when this process is gone")
    parser.add_argument(
        "--log", default=None, help="the log file, removed on exit when the parent is gone"
    )
    args = parser.parse_args(argv)
    bridge = LocalBridge(args.port, args.zmq_port)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    sys.stdout = sys.stderr  # later prints go to the log, not to a pipe nobody reads
    if args.parent is not None:
        import tornado.ioloop

        def check_parent() -> None:
            if os.getppid() != args.parent:  # orphaned: nobody will stop us or read the log
                if args.log:
                    with contextlib.suppress(OSError):
                        os.unlink(args.log)
                bridge.ioloop.stop()

        tornado.ioloop.PeriodicCallback(check_parent, _PARENT_POLL * 1000.0).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0


@dataclass(eq=False)
class ServerProcess:
    """A running server subprocess.

    Attributes:
        proc: the process.
        zmq_url: ``tcp://127.0.0.1:<port>`` of its ZeroMQ socket.
        web_url: ``http://127.0.0.1:<port>/static/``, the page to open in a browser.
        log_path: the server's log file.
    """

    proc: subprocess.Popen
    zmq_url: str
    web_url: str
    log_path: Path

    @property
    def running(self) -> bool:
        """True while the process is alive."""
        return self.proc.poll() is None

    def log_tail(self, lines: int = 8) -> str:
        """The last lines of the server's log."""
        return _tail(self.log_path, lines)

    def stop(self, timeout: float = 3.0) -> None:
        """Terminate the server (kill it if it does not exit within ``timeout`` [s])."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self.proc.stdout is not None:
            self.proc.stdout.close()
        with contextlib.suppress(OSError):
            self.log_path.unlink()


#: The server's log in the temporary folder: ``wmm-meshcat-<parent pid>-<random>.log``.
_LOG_PREFIX = "wmm-meshcat-"


def _remove_stale_logs() -> None:
    """Remove the logs of servers whose parent process is gone (a ``kill -9`` of both)."""
    folder = Path(tempfile.gettempdir())
    try:
        names = [n for n in os.listdir(folder) if n.startswith(_LOG_PREFIX) and n.endswith(".log")]
    except OSError:
        return
    for name in names:
        pid = name[len(_LOG_PREFIX) :].split("-", 1)[0]
        if not pid.isdigit():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            with contextlib.suppress(OSError):
                (folder / name).unlink()
        except OSError:
            pass


def _tail(path: Path, lines: int = 8) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").strip().splitlines()[-lines:])
    except OSError:
        return ""


def start_server(
    port: int | None = None, zmq_port: int | None = None, timeout: float = START_TIMEOUT
) -> ServerProcess:
    """Start the server (:func:`main`) in a new Python process; wait until it prints its URLs.

    Args:
        port: web server port, or ``None`` for the first free one from 7000.
        zmq_port: ZeroMQ port, or ``None`` for the first free one from 6000.
        timeout: [s] to wait for the server to start.

    Raises:
        ViewerError: the server exited (a port in use, a missing package) or
            did not start within ``timeout``; the message has its last log lines.
    """
    for name, number in (("port", port), ("zmq_port", zmq_port)):
        if number is not None and not (isinstance(number, int) and 0 < number < 65536):
            raise ViewerError(f"{name} must be an integer in 1..65535, got {number!r}")
    _remove_stale_logs()
    fd, log_name = tempfile.mkstemp(prefix=f"{_LOG_PREFIX}{os.getpid()}-", suffix=".log")
    log_path = Path(log_name)
    # -c, not -m wmm.viz.server: wmm.viz imports this module, and runpy warns
    # when a module it is asked to run as __main__ is already imported
    cmd = [sys.executable, "-u", "-c", _MAIN, "--parent", str(os.getpid()), "--log", log_name]
    if port is not None:
        cmd += ["--port", str(port)]
    if zmq_port is not None:
        cmd += ["--zmq-port", str(zmq_port)]
    env = dict(os.environ)
    package_parent = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_parent, env.get("PYTHONPATH")) if p)
    try:
        proc = subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=fd, env=env
        )
    except OSError as exc:
        log_path.unlink(missing_ok=True)
        raise ViewerError(f"cannot start the meshcat server ({' '.join(cmd)}): {exc}") from exc
    finally:
        os.close(fd)  # the child has its own copy
    stdout = cast(IO[bytes], proc.stdout)  # stdout=subprocess.PIPE: a pipe, never None
    urls: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    buffer = b""
    while len(urls) < 2:
        left = deadline - time.monotonic()
        if left <= 0 or proc.poll() is not None:
            break
        ready, _, _ = select.select([stdout], [], [], min(left, 0.2))
        if not ready:
            continue
        chunk = os.read(stdout.fileno(), 4096)
        if not chunk:
            proc.wait(timeout=max(left, 0.1))
            break
        buffer += chunk
        *lines, buffer = buffer.split(b"\n")
        for line in lines:
            key, _, value = line.decode("utf-8", "replace").strip().partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
    if len(urls) < 2:
        what = (
            f"exited with code {proc.returncode}"
            if proc.poll() is not None
            else f"did not start within {timeout:g} s"
        )
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        tail = _tail(log_path)
        log_path.unlink(missing_ok=True)
        hint = ""
        if "Address already in use" in tail or "EADDRINUSE" in tail:
            hint = (
                f" (port in use: web port {port}, ZeroMQ port {zmq_port}; pass other ports or None)"
            )
        raise ViewerError(f"the meshcat server {what}{hint}; its log ends with:\n{tail}")
    server = ServerProcess(proc, urls["zmq_url"], urls["web_url"], log_path)
    atexit.register(server.stop)
    return server
