"""``wmm`` and ``python -m wmm``: the command line (:func:`wmm.cli.main`) as a program.

:func:`run` installs the Ctrl-C handler (:mod:`wmm.interrupt`) on its first line, before
anything heavy is imported, runs the command line, and exits with its code, or, when
it was interrupted, prints one line and ends by SIGINT (docs/cli.md).
"""

from __future__ import annotations

import atexit
import os
import signal
import sys
import threading

from .interrupt import EXIT_INTERRUPTED, latch

__all__ = ["run"]


def run() -> None:  # pragma: no cover - the program; tested through subprocesses
    """The ``wmm`` program: install the handler, run :func:`wmm.cli.main`, exit with its
    code, or by SIGINT when it was interrupted."""
    latch.install(armed=False)
    latch.keep()  # the handler stays to the end: no KeyboardInterrupt after main
    try:
        latch.arm()
        from . import cli

        cli.PROGRAM = True
        code = cli.main()
        latch.disarm()
    except KeyboardInterrupt:  # landed outside main's own handling (its imports, its return)
        latch.disarm()
        print("wmm: interrupted", file=sys.stderr)
        code = EXIT_INTERRUPTED
    if code == EXIT_INTERRUPTED:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        os.kill(os.getpid(), signal.SIGINT)
    _exit(code)


def _exit(code: int) -> None:  # pragma: no cover - the program; tested through subprocesses
    """End the program with ``code``: what ``sys.exit`` does, without freeing every object.

    The interpreter's teardown after a run frees each module's objects one by one
    (Pinocchio's, matplotlib's, SciPy's): 0.15 to 0.2 s of a 4 s ``wmm run`` of the paper's
    scenario, measured (docs/performance.md, run 15). Here, when no thread but daemons is
    left, the ``atexit`` handlers run (the viewer's server, logging, multiprocessing's and
    weakref finalizers), Python's streams are flushed (a failed flush turns a success into
    120, Python's own code for it; a failure keeps its code), and the process ends at once
    (C's stdio buffers are not flushed: nothing wmm runs writes to them). With another
    thread still running, the interpreter's own exit waits for it as usual.
    """
    if any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not _MAIN):
        sys.exit(code)
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            code = code or 120
    os._exit(code)


_MAIN = threading.main_thread()


if __name__ == "__main__":  # pragma: no cover
    run()
