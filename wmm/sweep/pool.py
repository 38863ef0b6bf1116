"""Run independent tasks on worker processes: a local pool (the default) or a Dask cluster.

Each task is a picklable ``payload`` for a function named by ``"module:function"``
(the same name resolves in a local worker and on a cluster's workers, where wmm is
installed). The function's return value must be picklable too. Results reach the
caller's ``on_done`` one by one, as each task ends, in the process that called
:func:`run_tasks` (so that only it writes files).

**Failures.** A task whose function raises, or whose worker process dies (a
segmentation fault, the out-of-memory killer, ``kill -9``), is reported with its
reason and run once more on a fresh worker; the other tasks go on. The local pool
knows which task each worker holds, so a dead worker costs only its own task.

**Interruption.** On Ctrl-C the workers are stopped and :func:`run_tasks` re-raises
``KeyboardInterrupt``; every task already reported was reported whole.

**Local pool.** ``workers`` processes, each a fresh Python running :func:`_worker_main`
(no state is inherited from the caller: a worker is what a cluster's worker would
be; it gets the caller's ``sys.path``), importing wmm once and running tasks one
after another; tasks and results travel as pickles over its stdin and stdout.
SIGINT is ignored in the workers: Ctrl-C is the caller's to handle.

**Dask.** ``cluster="tcp://HOST:PORT"``: the tasks are submitted to an existing
``distributed`` scheduler (``pip install ".[cluster]"``); a worker that dies
makes Dask move the task elsewhere (its own retry), and a task the scheduler gives
up on (``KilledWorker``) is submitted once more. The address is checked first
(:func:`parse_cluster_address`); then the whole connect -- the TCP connection,
Dask's handshake and a first call to the scheduler (its identity) -- has
:data:`CONNECT_TIMEOUT` seconds in all (:func:`connect_cluster`): a peer that is not
a Dask scheduler (one that sends other bytes, an HTTP reply, or accepts and stays
silent) is a :class:`~wmm.errors.WmmError` within that time. Dask's own timeout
covers the TCP connection, not the handshake after it, and its reader takes the
first bytes of another protocol as the size of a frame to allocate.
"""

from __future__ import annotations

import asyncio
import contextlib
import gc
import importlib
import ipaddress
import os
import pickle
import re
import signal
import struct
import subprocess
import sys
import threading
import time
import traceback
import warnings
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import wait as wait_for
from typing import Any, NamedTuple

from ..errors import WmmError

__all__ = [
    "CLUSTER_FORMS",
    "Attempt",
    "Task",
    "TaskResult",
    "connect_cluster",
    "parse_cluster_address",
    "run_tasks",
]

#: [s] for the whole connect to a Dask scheduler (``--cluster``): the TCP connection, the
#: handshake and a first call; then a clear error.
CONNECT_TIMEOUT = 20.0
#: The ``--cluster`` addresses accepted, in words.
CLUSTER_FORMS = (
    "tcp://HOST:PORT (HOST a host name of at most 253 characters, an IPv4 address or an "
    "[IPv6] address in brackets; PORT 1-65535), e.g. tcp://127.0.0.1:8786"
)
_ADDRESS = re.compile(r"tcp://(?P<host>\[[0-9A-Fa-f:.]+\]|[^:/\[\]]+):(?P<port>[0-9]{1,5})")
_LABEL = re.compile(r"(?!-)[A-Za-z0-9-]{1,63}(?<!-)")


@dataclass(frozen=True)
class Task:
    """One unit of work: ``key`` names it (unique in a call), ``payload`` is its argument."""

    key: str
    payload: Any


class Attempt(NamedTuple):
    """One try of a task that failed: ``reason`` in words, the worker that ran it."""

    reason: str
    worker: str
    wall_time: float


class TaskResult(NamedTuple):
    """How a task ended.

    Attributes:
        key: the task's key.
        ok: the function returned (``value`` is its result).
        value: the result, or None.
        error: why the last attempt failed (the exception, or how its worker died), or None.
        failures: the attempts that failed before the last one.
        worker: which worker ran the last attempt.
        wall_time: [s] of the last attempt.
    """

    key: str
    ok: bool
    value: Any
    error: str | None
    failures: tuple[Attempt, ...]
    worker: str
    wall_time: float


def _resolve(name: str) -> Callable:
    module, _, attr = name.partition(":")
    return getattr(importlib.import_module(module), attr)


def _call(function: str, payload) -> tuple[bool, Any, str | None, float]:
    """``(ok, value, error, wall time)`` of one call (exceptions become data)."""
    t0 = time.perf_counter()
    try:
        value = _resolve(function)(payload)
    except Exception as exc:  # a failed task is data, not a dead worker
        last = traceback.extract_tb(exc.__traceback__)[-1:]
        where = f" at {last[0].filename}:{last[0].lineno}" if last else ""
        return False, None, f"{type(exc).__name__}: {exc}{where}", time.perf_counter() - t0
    return True, value, None, time.perf_counter() - t0


def _send(stream, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(struct.pack("!Q", len(data)) + data)
    stream.flush()


def _recv(stream):
    head = stream.read(8)
    if len(head) < 8:
        raise EOFError
    (n,) = struct.unpack("!Q", head)
    data = stream.read(n)
    if len(data) < n:
        raise EOFError
    return pickle.loads(data)


def _worker_main() -> None:  # pragma: no cover - runs in a worker process
    """A local worker: read ``(key, payload)`` frames on stdin, answer on stdout."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    frames_out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # whatever the tasks print goes to stderr, not into the frames
    sys.stdout = sys.stderr
    frames_in = sys.stdin.buffer
    function, path = _recv(frames_in)
    sys.path[:] = path
    while True:
        try:
            message = _recv(frames_in)
        except EOFError:
            return
        if message is None:
            return
        key, payload = message
        _send(frames_out, (key, *_call(function, payload)))


def _died(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"its worker process died ({name})"
    return f"its worker process died (exit code {code})"


class _Worker:
    def __init__(self, function: str, number: int) -> None:
        self.process = subprocess.Popen(
            [sys.executable, "-c", "from wmm.sweep.pool import _worker_main; _worker_main()"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            start_new_session=True,  # a Ctrl-C in the terminal reaches the caller only
        )
        _send(self.process.stdin, (function, list(sys.path)))
        self.name = f"local:{number}:{self.process.pid}"
        self.task: Task | None = None
        self.started = 0.0

    @property
    def readable(self):
        return self.process.stdout

    def give(self, task: Task) -> None:
        self.task, self.started = task, time.perf_counter()
        try:
            _send(self.process.stdin, (task.key, task.payload))
        except OSError:
            pass  # it died: its stdout says so

    def stop(self, kill: bool = False) -> None:
        if not kill:
            try:
                _send(self.process.stdin, None)
            except OSError:
                kill = True
        if kill:
            self.process.kill()
        try:
            self.process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        for stream in (self.process.stdin, self.process.stdout):
            if stream is not None:  # both are pipes (opened with PIPE)
                with contextlib.suppress(OSError):
                    stream.close()


def _run_local(
    function: str,
    tasks: Sequence[Task],
    workers: int,
    on_done: Callable[[TaskResult], None],
    retries: int,
) -> None:
    queue = deque(tasks)
    failures: dict[str, list[Attempt]] = {}
    pool: list[_Worker] = []
    number = 0

    def finish(task: Task, worker: _Worker, ok, value, error, wall) -> None:
        past = failures.setdefault(task.key, [])
        if not ok and len(past) < retries:
            past.append(Attempt(error, worker.name, wall))
            queue.appendleft(task)  # once more, next
            return
        on_done(TaskResult(task.key, ok, value, error, tuple(past), worker.name, wall))

    try:
        for _ in range(min(workers, len(queue))):
            number += 1
            pool.append(_Worker(function, number))
        for w in pool:
            if queue:
                w.give(queue.popleft())
        while any(w.task is not None for w in pool):
            busy = {w.readable: (w, w.task) for w in pool if w.task is not None}
            for ready in wait_for(list(busy)):
                w, task = busy[ready]
                try:
                    _, ok, value, error, wall = _recv(w.readable)
                except (EOFError, OSError, pickle.UnpicklingError):  # the worker died
                    code = w.process.wait()
                    wall = time.perf_counter() - w.started
                    w.task = None
                    w.stop(kill=True)
                    pool.remove(w)
                    finish(task, w, False, None, _died(code), wall)
                    if queue:
                        number += 1
                        fresh = _Worker(function, number)
                        pool.append(fresh)
                        fresh.give(queue.popleft())
                    continue
                w.task = None
                finish(task, w, ok, value, error, wall)
                if queue:
                    w.give(queue.popleft())
        for w in pool:
            w.stop()
    except BaseException:
        for w in pool:
            w.stop(kill=True)
        raise


def parse_cluster_address(text: str) -> str:
    """``text`` as a Dask scheduler's address, checked before anything connects: one of
    :data:`CLUSTER_FORMS` (Dask's other schemes, ``inproc://``, ``tls://`` with its
    certificates, ``ws://``, are not taken from the command line).

    Raises:
        WmmError: naming the address (cut to 80 characters) and the accepted form.
    """
    shown = repr(text if len(text) <= 80 else f"{text[:60]}... ({len(text)} characters)")

    def refuse(why: str) -> WmmError:
        return WmmError(f"--cluster {shown}: {why}; the accepted form is {CLUSTER_FORMS}")

    if not isinstance(text, str) or len(text) > 300:
        raise refuse("not a scheduler address (too long)")
    m = _ADDRESS.fullmatch(text)
    if m is None:
        scheme = text.partition("://")[0] if "://" in text else None
        if scheme is not None and scheme != "tcp":
            raise refuse(f"the scheme {scheme[:20]!r}:// is not taken")
        raise refuse("not tcp://HOST:PORT")
    host, port = m["host"], int(m["port"])
    if not 1 <= port <= 65535:
        raise refuse(f"port {port} is not in 1-65535")
    if host.startswith("["):
        try:
            ipaddress.IPv6Address(host[1:-1])
        except ValueError:
            raise refuse(f"{host} is not an IPv6 address") from None
    elif len(host) > 253 or not all(_LABEL.fullmatch(p) for p in host.split(".")):
        raise refuse(f"{host[:60]!r} is not a host name")
    return text


async def _identity(address: str, timeout: float) -> dict:
    """The scheduler's identity, through an asynchronous client that is closed after."""
    from distributed import Client

    # Dask's own timeout a little inside the whole one: a refused connection is reported
    # as such, not as the deadline.
    client = Client(
        address, asynchronous=True, timeout=f"{0.75 * timeout:g}s", set_as_default=False
    )
    try:
        await client
        return await client.scheduler.identity()
    finally:
        # Closed on every path (a cancelled handshake too): a client left half-built
        # prints warnings from its finaliser.
        with contextlib.suppress(Exception):
            await asyncio.wait_for(client.close(), 2.0)


def _in_thread(call: Callable[[], Any], timeout: float) -> tuple[bool, Any]:
    """``(done, what call() returned or raised)``, ``call()`` run in a daemon thread given
    ``timeout`` [s]; ``(False, None)`` if it has not returned by then."""
    box: list = []

    def target() -> None:
        try:
            box.append((True, call()))
        except BaseException as exc:  # handed to the caller
            box.append((False, exc))

    thread = threading.Thread(target=target, name="wmm-cluster-connect", daemon=True)
    thread.start()
    thread.join(timeout)
    if not box:
        return False, None
    return True, box[0][1]


def connect_cluster(address: str, timeout: float | None = None):
    """A ``distributed.Client`` of the Dask scheduler at ``address`` (checked by
    :func:`parse_cluster_address`), within ``timeout`` [s] (default
    :data:`CONNECT_TIMEOUT`) for the TCP connection, the handshake and a first call.

    Raises:
        WmmError: no Dask client installed; a bad address; nothing listens there; the peer
            is not a Dask scheduler or does not answer in time.
    """
    address = parse_cluster_address(address)
    timeout = CONNECT_TIMEOUT if timeout is None else float(timeout)
    try:
        from distributed import Client
    except ImportError:
        raise WmmError(
            "--cluster needs Dask's scheduler client: pip install 'wmm[cluster]' "
            "(or: pip install distributed)"
        ) from None
    start = time.monotonic()
    late = f"--cluster {address}: no answer from a Dask scheduler within {timeout:g} s"
    # An event loop of its own, in a thread: asyncio.wait_for cancels a handshake that
    # hangs, and the caller may have an event loop running.
    done, got = _in_thread(
        lambda: asyncio.run(asyncio.wait_for(_identity(address, timeout), timeout)),
        timeout + 5.0,
    )
    _collect_quietly()
    if not done or isinstance(got, (TimeoutError, asyncio.TimeoutError)):
        raise WmmError(late)
    if isinstance(got, KeyboardInterrupt):
        raise got
    if isinstance(got, BaseException):
        raise WmmError(_not_a_scheduler(address, got)) from None
    if not (isinstance(got, dict) and got.get("type") == "Scheduler"):
        raise WmmError(f"--cluster {address}: answers, but is not a Dask scheduler")
    left = max(timeout - (time.monotonic() - start), 1.0)
    done, got = _in_thread(
        lambda: Client(address, timeout=f"{left:g}s", set_as_default=False), left + 5.0
    )
    if not done:
        raise WmmError(late)
    if isinstance(got, BaseException):
        _collect_quietly()
        raise WmmError(_not_a_scheduler(address, got)) from None
    return got


def _not_a_scheduler(address: str, exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    text = text if len(text) <= 160 else text[:150] + "..."
    if isinstance(exc, OSError):
        return f"--cluster {address}: cannot connect to a Dask scheduler ({text})"
    return (
        f"--cluster {address}: not a Dask scheduler (it answered what Dask cannot read: "
        f"{type(exc).__name__}: {text})"
    )


def _collect_quietly() -> None:
    """Collect the client a failed connect left half-built, without the warnings its
    finaliser prints (a coroutine never awaited) on the user's terminal."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hook = sys.unraisablehook
        sys.unraisablehook = lambda _: None
        try:
            gc.collect()
        finally:
            sys.unraisablehook = hook


def _run_dask(
    function: str,
    tasks: Sequence[Task],
    address: str,
    on_done: Callable[[TaskResult], None],
    retries: int,
    on_ready: Callable[[], None] | None = None,
) -> None:
    from distributed import as_completed  # connect_cluster says so if it is not installed

    client = connect_cluster(address)
    failures: dict[str, list[Attempt]] = {}
    by_future = {}
    try:
        if on_ready is not None:
            on_ready()
        for task in tasks:
            fut = client.submit(_call, function, task.payload, key=f"wmm-{task.key}", pure=False)
            by_future[fut] = task
        pending = as_completed(list(by_future), loop=client.loop)
        for fut in pending:
            task = by_future.pop(fut)
            worker = "dask"
            try:
                ok, value, error, wall = fut.result()
                who = client.who_has(fut).get(fut.key) or ()
                worker = f"dask:{next(iter(who))}" if who else "dask"
            except Exception as exc:  # KilledWorker, a lost connection: the worker died
                ok, value, error, wall = (
                    False,
                    None,
                    f"its Dask worker died ({type(exc).__name__}: {exc})",
                    0.0,
                )
            past = failures.setdefault(task.key, [])
            if not ok and len(past) < retries:
                past.append(Attempt(error, worker, wall))
                again = client.submit(
                    _call,
                    function,
                    task.payload,
                    key=f"wmm-{task.key}-retry{len(past)}",
                    pure=False,
                )
                by_future[again] = task
                pending.add(again)
                continue
            on_done(TaskResult(task.key, ok, value, error, tuple(past), worker, wall))
    finally:
        for fut in by_future:
            fut.cancel()
        client.close()


def run_tasks(
    function: str,
    tasks: Sequence[Task],
    on_done: Callable[[TaskResult], None],
    *,
    workers: int | None = None,
    cluster: str | None = None,
    retries: int = 1,
    on_ready: Callable[[], None] | None = None,
) -> None:
    """Run ``function(task.payload)`` for every task (module docstring); ``on_done(result)``
    as each ends.

    Args:
        function: ``"module:function"``, importable where the tasks run.
        tasks: the tasks (unique keys).
        on_done: called in this process with each :class:`TaskResult`.
        workers: local worker processes (default: the machine's cores).
        cluster: a Dask scheduler's address, instead of the local pool.
        retries: further attempts of a task that failed (raised, or its worker died).
        on_ready: called once before the first task is handed out, once the cluster has
            answered (a sweep creates its folder then); not called without tasks.

    Raises:
        WmmError: no Dask client, a bad address, or no Dask scheduler answers at
            ``cluster`` within :data:`CONNECT_TIMEOUT` (:func:`connect_cluster`).
        KeyboardInterrupt: Ctrl-C (the workers are stopped first).
    """
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        raise WmmError("run_tasks: task keys must be unique")
    if not tasks:
        return
    if cluster is not None:
        _run_dask(function, tasks, cluster, on_done, retries, on_ready)
    else:
        n = workers if workers is not None else (os.cpu_count() or 1)
        if n < 1:
            raise WmmError(f"--workers must be >= 1, got {n}")
        if on_ready is not None:
            on_ready()
        _run_local(function, tasks, n, on_done, retries)
