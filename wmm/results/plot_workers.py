"""The plots drawn in other processes, beside the run (issue 13).

``wmm run``'s eight figures cost a fresh process 1.1-1.4 s: matplotlib's import (about
0.5 s) and each figure's build and PNG (70-120 ms). None of it needs the run until the
run is over. :class:`PlotWorkers` starts its processes when the scenario has been checked;
each imports matplotlib while the run goes on (on another core) and then waits. When the
run is over, :meth:`PlotWorkers.submit` sends each worker the plot data and its share of
:data:`~wmm.results.plots.PLOT_FILES` (worker ``i`` of ``k`` draws ``PLOT_FILES[i::k]``),
the caller writes its other files meanwhile, and :meth:`PlotWorkers.collect` waits for
the figures. Each figure is drawn by :func:`~wmm.results.plots.write_plots` as in one
process: the same files, byte for byte (tests/results/test_plot_workers.py).

Whatever goes wrong in a worker (it could not start, import or draw; it died), its share
is drawn in the calling process instead, where an error in a figure is raised as it would
have been without workers. A worker is in its own process group, so the terminal's Ctrl-C
reaches only the caller, which ends the workers (:meth:`PlotWorkers.close`); a worker whose
caller has gone reads the end of its input and exits.

How many: :func:`worker_count`, from ``WMM_PLOT_WORKERS`` (unset: one when this process
may use two cores or more, else none: on one core a worker only adds its start to the
run's time).
"""

from __future__ import annotations

import contextlib
import logging
import os
import pickle
import signal
import subprocess
import sys
from pathlib import Path

from ..errors import WmmError
from .plots import PLOT_FILES, PlotData, agg_pyplot, write_plots

__all__ = ["ENV", "MAX_WORKERS", "PlotWorkers", "worker_count"]

_log = logging.getLogger(__name__)

#: The environment variable that sets how many plot workers ``wmm run`` starts: ``0`` for
#: none (every figure in the ``wmm`` process), ``1`` to ``MAX_WORKERS``, or unset for
#: :func:`worker_count`'s default.
ENV = "WMM_PLOT_WORKERS"

#: The most plot workers: one per figure.
MAX_WORKERS = len(PLOT_FILES)

#: The default's count, where this process may use two cores or more. One worker draws
#: the eight figures in 0.5-0.6 s after the run. Two draw them in 0.3-0.4 s, but their
#: imports (0.8 s of CPU each) slowed the run itself by 0.25-0.3 s on two cores, and the
#: run ended no sooner (docs/performance.md, run 17).
_DEFAULT_WORKERS = 1


#: A worker's program: a lower priority first (it shares a core with the run only when
#: no other is free, and the run's core is the run's), then :func:`_main`.
_WORKER = (
    "import os\n"
    "if hasattr(os, 'nice'):\n"
    "    os.nice(10)\n"
    "from wmm.results.plot_workers import _main\n"
    "_main()\n"
)


def _usable_cores() -> int:
    """The cores this process may run on (its CPU affinity, where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def worker_count() -> int:
    """How many plot workers to start: ``WMM_PLOT_WORKERS`` when set, else
    1 when this process may use at least two cores, else 0.

    Raises:
        WmmError: ``WMM_PLOT_WORKERS`` is not a whole number from 0 to 8.
    """
    raw = os.environ.get(ENV, "").strip()
    if not raw:
        return _DEFAULT_WORKERS if _usable_cores() >= 2 else 0
    try:
        count = int(raw)
    except ValueError:
        count = -1
    if not 0 <= count <= MAX_WORKERS:
        raise WmmError(
            f"{ENV}={raw!r}: must be a whole number from 0 (draw the plots in the wmm "
            f"process) to {MAX_WORKERS}"
        )
    return count


def _worker_env() -> dict[str, str]:
    """The workers' environment: this one, with the folder that holds this ``wmm`` package
    first on ``PYTHONPATH`` (so a worker imports the same code, wherever it came from)."""
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    return env


class PlotWorkers:
    """``count`` worker processes that draw a run's figures, started by :meth:`start` (or on
    entering it as a context manager) and ended by :meth:`close` (or on leaving it).

    Args:
        count: how many workers; 0 starts none (then :meth:`submit` and :meth:`collect`
            draw every figure in this process).
    """

    def __init__(self, count: int) -> None:
        self._count = count
        self._procs: list[subprocess.Popen] = []
        self._shares: list[tuple[subprocess.Popen | None, list[str]]] = []
        self._job: tuple[Path, PlotData] | None = None

    def start(self) -> PlotWorkers:
        """Start the workers. A Ctrl-C meanwhile ends those started, then is raised: it is
        held while a process is being made, so none is made that this object does not end."""
        try:
            for _ in range(self._count - len(self._procs)):
                with _sigint_held():
                    try:
                        proc = subprocess.Popen(
                            [sys.executable, "-c", _WORKER],
                            stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE,
                            env=_worker_env(),
                            start_new_session=True,
                        )
                    except OSError as exc:  # no process to be had: the figures are drawn here
                        _log.debug("plot worker not started: %s", exc)
                        break
                    self._procs.append(proc)
        except BaseException:
            self.close()
            raise
        return self

    @property
    def count(self) -> int:
        """How many workers were started."""
        return len(self._procs)

    def submit(self, out_dir: str | Path, data: PlotData) -> None:
        """Send each worker its share of :data:`PLOT_FILES` to draw into ``out_dir``, and
        return (the figures are collected by :meth:`collect`). Without workers, nothing
        is sent: :meth:`collect` draws them all."""
        self._job = (Path(out_dir), data)
        k = len(self._procs)
        if not k:
            self._shares = [(None, list(PLOT_FILES))]
            return
        self._shares = []
        for i, proc in enumerate(self._procs):
            names = list(PLOT_FILES[i::k])
            try:
                pickle.dump((str(out_dir), data, names), proc.stdin, protocol=5)
                proc.stdin.close()
            except (OSError, pickle.PicklingError) as exc:
                _log.debug("plot worker %d not sent its figures: %s", proc.pid, exc)
                proc.kill()
                self._shares.append((None, names))
            else:
                self._shares.append((proc, names))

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
        for proc, names in self._shares:
            paths = None if proc is None else _reply(proc, len(names))
            if paths is None:
                paths = write_plots(out_dir, data, names)
            drawn.update(zip(names, paths, strict=True))
        self._job = None
        return [drawn[n] for n in PLOT_FILES]

    def close(self) -> None:
        """End the workers still running (a run that stopped before its plots), and wait
        for each (a Ctrl-C meanwhile is raised after)."""
        procs, self._procs = self._procs, []
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
        interrupted = None
        for proc in procs:
            while True:
                try:
                    proc.wait()
                    break
                except KeyboardInterrupt as exc:  # the wait is a moment: finish it
                    interrupted = exc
            for stream in (proc.stdin, proc.stdout):
                if stream is not None and not stream.closed:
                    stream.close()
        if interrupted is not None:
            raise interrupted

    def __enter__(self) -> PlotWorkers:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()


@contextlib.contextmanager
def _sigint_held():
    """SIGINT held (blocked, then delivered) within the block, where the OS can do that.
    (A worker made meanwhile starts with it blocked, too: it ignores SIGINT anyway.)"""
    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:
        yield
        return
    before = mask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, before)


def _reply(proc: subprocess.Popen, count: int) -> list[Path] | None:
    """A worker's ``count`` drawn paths, or ``None`` when it failed (logged at debug level)."""
    try:
        reply = pickle.load(proc.stdout)
    except (EOFError, OSError, pickle.UnpicklingError) as exc:
        reply = ("error", f"no reply ({type(exc).__name__})")
    proc.wait()
    if _is_reply(reply) and reply[0] == "ok" and len(reply[1]) == count and proc.returncode == 0:
        return [Path(p) for p in reply[1]]
    why = reply[1] if _is_reply(reply) else f"a reply of {type(reply).__name__}"
    _log.debug("plot worker %d failed (exit %s): %s", proc.pid, proc.returncode, why)
    return None


def _is_reply(reply) -> bool:
    return isinstance(reply, tuple) and len(reply) == 2 and isinstance(reply[1], (list, str))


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


def _serve() -> int:
    """A worker: import matplotlib, read one job from stdin, draw it, reply on stdout."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the caller handles Ctrl-C, and ends us
    reply_to = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything printed goes to stderr: stdout carries only the reply
    _warm_up()
    try:
        out_dir, data, names = pickle.load(sys.stdin.buffer)
    except EOFError:  # the caller needs no plots after all, or has gone
        return 0
    try:
        reply = ("ok", [str(p) for p in write_plots(out_dir, data, names)])
    except Exception as exc:  # the caller draws this share itself, and sees the error
        reply = ("error", f"{type(exc).__name__}: {exc}")
    try:
        pickle.dump(reply, reply_to, protocol=5)
        reply_to.close()
    except OSError:  # the caller has gone
        return 1
    return 0


def _main() -> None:  # pragma: no cover - the worker process; tested through it
    """The worker process: :func:`_serve`, then an exit without the interpreter's teardown
    (0.2-0.3 s of freeing matplotlib's objects one by one, which the caller would wait for;
    every file is closed by then)."""
    code = _serve()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            code = code or 1
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover - the worker process; tested through it
    _main()
