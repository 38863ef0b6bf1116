"""The plots drawn in other processes, beside the run (issue 13).

``wmm run``'s eight figures cost a fresh process 1.1-1.4 s: matplotlib's import (about
0.5 s) and each figure's build and PNG (70-120 ms). None of it needs the run until the
run is over. :class:`PlotWorkers` starts its first process when the scenario has been
checked; it imports matplotlib while the run goes on (on another core), says it is ready
(:data:`READY` on its reply pipe) and waits. The run's progress callback
(:meth:`PlotWorkers.poll`) then starts the next, so that no two import at once beside the
run. When the run is over, :meth:`PlotWorkers.submit` sends each worker ready by then the
plot data and its share of :data:`~wmm.results.plots.PLOT_FILES` (worker ``i`` of ``k``
draws ``PLOT_FILES[i::k]``), the caller writes its other files meanwhile, and
:meth:`PlotWorkers.collect` waits for the figures. Each figure is drawn by
:func:`~wmm.results.plots.write_plots` as in one process: the same files, byte for byte
(tests/results/test_plot_workers.py).

Whatever goes wrong in a worker (it could not start, import or draw; it died; it took no
job or gave no reply within :data:`REPLY_TIMEOUT`), its share is drawn in the calling
process instead, where an error in a figure is raised as it would have been without
workers. A worker imports from the caller's ``sys.path`` (not from the folder it was
started in), prints to the caller's stderr (never to its stdout), and replies on a pipe of
its own. It is in its own process group, so the terminal's Ctrl-C reaches only the caller,
which ends the workers (:meth:`PlotWorkers.close`); a worker whose caller has gone reads
the end of its input and exits, or, while drawing, stops before its next figure. POSIX
only (pipes passed to a child, ``select`` on them): elsewhere no worker starts.

How many: :func:`worker_count`, from ``WMM_PLOT_WORKERS`` (unset: two when this process
may use two cores or more, else none: on one core a worker only adds its start to the
run's time).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import pickle
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

from ..errors import WmmError
from ..interrupt import latch
from .plots import PLOT_FILES, PlotData, agg_pyplot, write_plots

__all__ = [
    "ENV",
    "MAX_WORKERS",
    "READY",
    "READY_TIMEOUT",
    "REPLY_TIMEOUT",
    "PlotWorkers",
    "worker_count",
]

_log = logging.getLogger(__name__)

#: The environment variable that sets how many plot workers ``wmm run`` starts: ``0`` for
#: none (every figure in the ``wmm`` process), ``1`` to ``MAX_WORKERS``, or unset for
#: :func:`worker_count`'s default.
ENV = "WMM_PLOT_WORKERS"

#: The most plot workers: one per figure.
MAX_WORKERS = len(PLOT_FILES)

#: [s] from :meth:`PlotWorkers.submit` within which a worker must take its job and reply;
#: after it the worker is ended and its figures are drawn by the caller. The paper's eight
#: figures take a worker 0.5 s; 10,000 obstacles a few seconds.
REPLY_TIMEOUT = 600.0

#: The default's count, where this process may use two cores or more. One worker draws
#: the eight figures in 0.5-0.6 s after the run, two in 0.3-0.4 s. Started together, two
#: workers' imports (0.8 s of CPU each) slowed the run itself by 0.25-0.3 s on two cores,
#: and it ended no sooner; so the second starts when the first is ready
#: (:meth:`PlotWorkers.poll`), and one core is the run's throughout (docs/performance.md,
#: run 17).
_DEFAULT_WORKERS = 2

#: What a worker writes on its reply pipe once it is ready to draw.
READY = b"R"

#: [s] that :meth:`PlotWorkers.submit` waits for the first worker to be ready when none is
#: (a run shorter than the worker's imports, 0.5-1 s); after it, the figures are drawn by
#: the caller.
READY_TIMEOUT = 10.0

#: [s] between two looks of :meth:`PlotWorkers.poll` at whether the newest worker is ready.
_POLL_PERIOD = 0.05

#: Workers need POSIX: a pipe passed to the child (``pass_fds``) and ``select`` on pipes.
_POSIX = os.name == "posix"


def _program() -> str:
    """A worker's program (``python -c``): this process's ``sys.path`` (so it imports what
    this process would, not what lies in the folder it was started in), a lower priority
    (it gives way where the cores are busy), then :func:`_main`, or a quiet exit (the
    caller draws) where wmm cannot be imported."""
    return (
        "import sys\n"
        f"sys.path[:] = {sys.path!r}\n"
        "import os\n"
        "try:\n"
        "    if hasattr(os, 'nice'):\n"
        "        os.nice(10)\n"
        "    from wmm.results.plot_workers import _main\n"
        "except BaseException:\n"
        "    os._exit(3)\n"
        "_main(int(sys.argv[1]))\n"
    )


def _usable_cores() -> int:
    """The cores this process may run on (its CPU affinity, where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def worker_count() -> int:
    """How many plot workers to start: ``WMM_PLOT_WORKERS`` when set, else 2 when this
    process may use at least two cores (on POSIX), else 0.

    Raises:
        WmmError: ``WMM_PLOT_WORKERS`` is not a whole number from 0 to 8.
    """
    raw = os.environ.get(ENV, "").strip()
    if not raw:
        return _DEFAULT_WORKERS if _POSIX and _usable_cores() >= 2 else 0
    count = int(raw) if raw.isascii() and raw.isdigit() else -1
    if not 0 <= count <= MAX_WORKERS:
        raise WmmError(
            f"{ENV}={raw!r}: must be a whole number from 0 (draw the plots in the wmm "
            f"process) to {MAX_WORKERS}"
        )
    return count


class _Worker:
    """A worker process, its job's pipe (its stdin) and its reply's pipe (``reply``: our
    end of the pipe whose other end the worker writes)."""

    def __init__(self, proc: subprocess.Popen, reply: int) -> None:
        self.proc, self.reply = proc, reply
        #: Whether it has said it is ready (matplotlib imported, :data:`READY` read).
        self.ready = False

    def check_ready(self, timeout: float = 0.0) -> bool:
        """Whether it is ready, waiting at most ``timeout`` [s] for its :data:`READY` byte
        (read if it is there)."""
        try:
            if not self.ready and self.reply >= 0 and _wait_for(self.reply, timeout):
                self.ready = os.read(self.reply, len(READY)) == READY
                if not self.ready:  # it died before it was ready
                    self.end()
        except (OSError, ValueError) as exc:  # not to be read: as good as dead
            _log.debug("plot worker %d unreadable: %r", self.proc.pid, exc)
            self.end()
        return self.ready

    def end(self) -> None:
        """Kill it if it runs, and close our ends of its pipes (the caller waits for it)."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.close_pipes()

    def close_pipes(self) -> None:
        stdin = self.proc.stdin
        if stdin is not None and not stdin.closed:
            with contextlib.suppress(OSError):
                stdin.close()
        if self.reply >= 0:
            os.close(self.reply)
            self.reply = -1


class PlotWorkers:
    """``count`` worker processes that draw a run's figures, started by :meth:`start` (or on
    entering it as a context manager) and ended by :meth:`close` (or on leaving it).

    Args:
        count: how many workers; 0 starts none (then :meth:`submit` and :meth:`collect`
            draw every figure in this process). None start where the OS is not POSIX.
    """

    def __init__(self, count: int) -> None:
        self._count = count if _POSIX else 0
        self._workers: list[_Worker] = []
        self._shares: list[tuple[_Worker | None, list[str]]] = []
        self._job: tuple[Path, PlotData] | None = None
        self._deadline = 0.0
        self._looked = -math.inf
        self._spawn_failed = False

    def start(self) -> PlotWorkers:
        """Start the first worker; :meth:`poll` starts each next one when the one before is
        ready, so that no two import at once beside the run. A Ctrl-C meanwhile ends those
        started, then is raised: where the program's Ctrl-C latch is installed
        (:mod:`wmm.interrupt`), it is held while a process is being made, so none is made
        that this object does not end."""
        if self._count > len(self._workers) == 0:
            self._start_one()
        return self

    def poll(self) -> None:
        """Start the next worker if the newest is ready (at most every 0.05 s a look; cheap
        enough for a run's progress callback)."""
        if len(self._workers) >= self._count or self._spawn_failed:
            return
        now = time.monotonic()
        if now - self._looked < _POLL_PERIOD:
            return
        self._looked = now
        try:
            if not self._workers or self._workers[-1].check_ready():
                self._start_one()
        except Exception as exc:  # the figures are drawn anyway: never fail the run for it
            _log.debug("plot workers: no more started: %r", exc)
            self._spawn_failed = True

    def wait_ready(self, timeout: float) -> int:
        """Start the workers one after the other, each when the one before is ready, and
        wait for all to be ready, for at most ``timeout`` [s]; return how many are (for a
        caller with nothing to do meanwhile, and the tests)."""
        deadline = time.monotonic() + timeout
        while not self._workers or self._workers[-1].check_ready(deadline - time.monotonic()):
            if len(self._workers) >= self._count or self._spawn_failed:
                break
            self._start_one()
        return sum(w.ready for w in self._workers)

    def _start_one(self) -> None:
        """One more worker; where none can be made, no more tries (the figures are drawn
        anyway). A Ctrl-C meanwhile ends every worker started, then is raised."""
        try:
            with latch.deferred():
                worker = _spawn()
                if worker is None:  # no process to be had: the figures are drawn here
                    self._spawn_failed = True
                else:
                    self._workers.append(worker)
        except KeyboardInterrupt:
            self.close()
            raise
        except Exception as exc:  # never fail the run for a worker
            _log.debug("plot worker not started: %r", exc)
            self._spawn_failed = True

    @property
    def count(self) -> int:
        """How many workers were started."""
        return len(self._workers)

    def submit(self, out_dir: str | Path, data: PlotData) -> None:
        """Send each worker its share of :data:`PLOT_FILES` to draw into ``out_dir``, and
        return (the figures are collected by :meth:`collect`). Without workers, nothing
        is sent: :meth:`collect` draws them all. A worker that cannot be sent its share
        (it has died, the data does not pickle) is ended: its share is drawn here."""
        self._job = (Path(out_dir), data)
        self._deadline = time.monotonic() + REPLY_TIMEOUT
        # The workers ready by now share the figures; one still importing would make them
        # wait for it, and is ended (the first takes them all if none is ready yet).
        ready = [w for w in self._workers if w.check_ready()]
        if not ready and self._workers and self._workers[0].check_ready(READY_TIMEOUT):
            ready = self._workers[:1]  # a short run: the first was nearly ready
        for worker in self._workers:
            if worker not in ready:
                worker.end()
                worker.proc.wait()  # killed: a moment
        k = len(ready)
        if not k:
            self._shares = [(None, list(PLOT_FILES))]
            return
        self._shares = []
        for i, worker in enumerate(ready):
            names = list(PLOT_FILES[i::k])
            try:
                payload = pickle.dumps((str(out_dir), data, names), protocol=5)
                _send(worker.proc.stdin, payload, self._deadline)
            except Exception as exc:
                _log.debug("plot worker %d not sent its figures: %r", worker.proc.pid, exc)
                worker.end()
                self._shares.append((None, names))
            else:
                self._shares.append((worker, names))

    def collect(self) -> list[Path]:
        """Wait for the figures of :meth:`submit`; draw here the share of a worker that
        failed. Returns the paths in the order of :data:`PLOT_FILES`.

        Raises:
            whatever :func:`~wmm.results.plots.write_plots` raises for a figure drawn here.
        """
        if self._job is None:
            raise RuntimeError("PlotWorkers.collect before submit")
        out_dir, data = self._job
        drawn: dict[str, Path] = {}
        for worker, names in self._shares:
            paths = None if worker is None else _reply(worker, len(names), self._deadline)
            if paths is None:
                paths = write_plots(out_dir, data, names)
            drawn.update(zip(names, paths, strict=True))
        self._job = None
        return [drawn[n] for n in PLOT_FILES]

    def close(self) -> None:
        """End the workers still running (a run that stopped before its plots), and wait
        for each (a Ctrl-C meanwhile is raised after)."""
        workers, self._workers = self._workers, []
        for worker in workers:
            worker.end()
        interrupted = None
        for worker in workers:
            while True:
                try:
                    worker.proc.wait()
                    break
                except KeyboardInterrupt as exc:  # the wait is a moment: finish it
                    interrupted = exc
        if interrupted is not None:
            raise interrupted

    def __enter__(self) -> PlotWorkers:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()


def _spawn() -> _Worker | None:
    """A worker started: its stdin our pipe for the job, its stdout our stderr (what it
    prints is never mixed with ours), and a pipe for its reply; ``None`` if it could not be
    started."""
    try:
        r, w = os.pipe()
    except OSError as exc:  # no descriptors to be had
        _log.debug("plot worker not started: %r", exc)
        return None
    try:
        proc = subprocess.Popen(
            [sys.executable, "-c", _program(), str(w)],
            stdin=subprocess.PIPE,
            stdout=2,
            pass_fds=(w,),
            start_new_session=True,
        )
    except (OSError, ValueError) as exc:
        os.close(r)
        os.close(w)
        _log.debug("plot worker not started: %r", exc)
        return None
    os.close(w)  # the worker's end: the reply's end of file is the worker's
    return _Worker(proc, r)


def _wait_for(fd: int, timeout: float, write: bool = False) -> bool:
    """Whether ``fd`` can be read (``write``: written) within ``timeout`` [s]: ``poll``,
    which takes any descriptor (``select`` refuses those from 1024 on)."""
    poller = select.poll()
    poller.register(fd, select.POLLOUT if write else select.POLLIN)
    return bool(poller.poll(max(0, math.ceil(timeout * 1000.0))))


class _TimedOut(OSError):
    """A worker did not take its job or reply before the deadline."""


def _send(stream, payload: bytes, deadline: float) -> None:
    """Write ``payload`` into the worker's stdin and close it, by ``deadline``."""
    fd = stream.fileno()
    os.set_blocking(fd, False)
    view = memoryview(payload)
    while view:
        left = deadline - time.monotonic()
        if left <= 0 or not _wait_for(fd, left, write=True):
            raise _TimedOut(f"the job not taken within {REPLY_TIMEOUT:g} s")
        try:
            view = view[os.write(fd, view[:65536]) :]
        except BlockingIOError:
            continue
    stream.close()


def _read_all(fd: int, deadline: float) -> bytes:
    """What the worker writes on its reply pipe, to its end, by ``deadline``."""
    chunks = []
    while True:
        left = deadline - time.monotonic()
        if left <= 0 or not _wait_for(fd, left):
            raise _TimedOut(f"no reply within {REPLY_TIMEOUT:g} s")
        chunk = os.read(fd, 65536)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)


def _reply(worker: _Worker, count: int, deadline: float) -> list[Path] | None:
    """A worker's ``count`` drawn paths, or ``None`` when it failed (logged at debug level:
    then it has been ended, and the caller draws its share)."""
    try:
        raw = _read_all(worker.reply, deadline)
        if not worker.ready:  # its READY byte is still in front of the reply
            if raw[: len(READY)] != READY:
                raise ValueError("no ready byte before the reply")
            raw = raw[len(READY) :]
        reply = pickle.loads(raw)
    except Exception as exc:  # no reply, a truncated or garbled one, the deadline
        reply = ("error", f"no reply ({exc!r})")
        worker.end()
    worker.close_pipes()
    worker.proc.wait()
    ok = (
        isinstance(reply, tuple)
        and len(reply) == 2
        and reply[0] == "ok"
        and isinstance(reply[1], list)
        and len(reply[1]) == count
        and worker.proc.returncode == 0
    )
    if ok:
        return [Path(p) for p in reply[1]]
    _log.debug(
        "plot worker %d failed (exit %s): %.200r", worker.proc.pid, worker.proc.returncode, reply
    )
    return None


def _warm_up() -> None:
    """Draw a small figure and a small 3-D one into memory: what a fresh process does the
    first time (fonts loaded, the PNG writer imported) then happens while the run goes
    on. 0.08 s; drawing every figure once instead (0.8 s) saved no more."""
    import io

    plt = agg_pyplot()
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1], label="a")
    ax.set(xlabel="x", ylabel="y", title="t")
    ax.legend()
    fig.savefig(io.BytesIO(), format="png", dpi=20)
    plt.close(fig)
    fig = plt.figure(figsize=(2, 2))
    ax = fig.add_subplot(projection="3d")
    ax.plot([0, 1], [0, 1], [0, 1], label="a")
    ax.legend()
    fig.savefig(io.BytesIO(), format="png", dpi=20)
    plt.close(fig)


def _serve(reply_fd: int) -> int:
    """A worker: import matplotlib, read one job from stdin, draw it (stopping before a
    figure once its caller has gone), reply on ``reply_fd``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the caller handles Ctrl-C, and ends us
    caller = os.getppid()
    _warm_up()
    try:
        os.write(reply_fd, READY)
    except OSError:  # the caller has gone
        return 1
    try:
        out_dir, data, names = pickle.load(sys.stdin.buffer)
    except Exception:  # no job: the caller needs no plots after all, or has gone
        return 0
    paths = []
    try:
        for name in names:
            if os.getppid() != caller:  # the caller has gone: draw nothing more for it
                return 1
            paths += write_plots(out_dir, data, [name])
        reply = ("ok", [str(p) for p in paths])
    except Exception as exc:  # the caller draws this share itself, and sees the error
        reply = ("error", f"{type(exc).__name__}: {exc}")
    try:
        with os.fdopen(reply_fd, "wb") as f:
            pickle.dump(reply, f, protocol=5)
    except OSError:  # the caller has gone
        return 1
    return 0


def _main(reply_fd: int) -> None:  # pragma: no cover - the worker process; tested through it
    """The worker process: :func:`_serve`, then an exit without the interpreter's teardown
    (0.2-0.3 s of freeing matplotlib's objects one by one, which the caller would wait for;
    every file is closed by then)."""
    code = _serve(reply_fd)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            code = code or 1
    os._exit(code)
