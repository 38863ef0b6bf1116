"""``wmm`` and ``python -m wmm``: the command line (:func:`wmm.cli.main`) as a program.

:func:`run` installs the Ctrl-C handler (:mod:`wmm.interrupt`) on its first line, before
anything heavy is imported, runs the command line, and exits with its code, or, when
it was interrupted, prints one line and ends by SIGINT (docs/cli.md).
"""

from __future__ import annotations

import os
import signal
import sys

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

        code = cli.main()
        latch.disarm()
    except KeyboardInterrupt:  # landed outside main's own handling (its imports, its return)
        latch.disarm()
        print("wmm: interrupted", file=sys.stderr)
        code = EXIT_INTERRUPTED
    code = _flushed(code)
    if code == EXIT_INTERRUPTED:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        os.kill(os.getpid(), signal.SIGINT)
    sys.exit(code)


def _flushed(code: int) -> int:
    """``code`` once stdout and stderr are flushed. A stream that takes nothing more (a closed
    pipe, a full device) turns a success into ``wmm.cli.EXIT_OUTPUT`` (120), as Python's own
    exit would, and is pointed at the null device, so that the interpreter's last flush
    neither fails again nor prints "Exception ignored" (the remedy of Python's
    documentation, "Note on SIGPIPE")."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            from .cli import EXIT_OUTPUT

            code = code or EXIT_OUTPUT
            try:
                null = os.open(os.devnull, os.O_WRONLY)
                os.dup2(null, stream.fileno())
                os.close(null)
            except (OSError, ValueError):  # no descriptor behind it: nothing to flush later
                pass
    return code


if __name__ == "__main__":  # pragma: no cover
    run()
