"""Ctrl-C for the ``wmm`` program: caught from its first line, handled once, one exit path.

The console script and ``python -m wmm`` start in :func:`wmm.__main__.run`, which
installs :data:`latch` before anything heavy is imported, then runs
:func:`wmm.cli.main`. An
interrupted ``wmm`` prints ``wmm: interrupted``, leaves nothing half-written, and
then ends by SIGINT, as a shell expects (``$?`` is 130; Python's ``subprocess``
reports -2): the same wherever the signal lands, from the first import to the
last file written. :func:`wmm.cli.main` called in-process returns 130 instead.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable
from types import FrameType
from typing import Any

__all__ = ["EXIT_INTERRUPTED", "latch"]

#: The exit code of an interrupted command, as :func:`wmm.cli.main` returns it.
EXIT_INTERRUPTED = 130


class _InterruptLatch:
    """Ctrl-C that cannot be lost, and that cannot escape twice.

    Python turns SIGINT into a KeyboardInterrupt wherever the program is; some
    imports (trimesh, under yourdfpy) catch BaseException around optional
    imports and swallow it, and the run went on. The handler here sets a flag and,
    once *armed*, raises KeyboardInterrupt once; :meth:`check` (at every progress
    update and before results are written) raises again when the flag is set. A
    second SIGINT only sets the flag, so the KeyboardInterrupt that the command line
    handles is the only one, and its message and exit path are the same wherever
    the signal lands. Unarmed (while the program is entering its ``try``), a signal
    is only recorded, and :meth:`arm` raises it inside the ``try``.

    Where Python cannot pass the KeyboardInterrupt on (a callback from compiled code,
    a ``__del__``), it reports it to :data:`sys.unraisablehook` as "Exception
    ignored" with a traceback; while installed, the latch's hook drops that one report
    (the flag stays set and :meth:`check` raises) and hands every other to the hook it
    replaced. Known places of that kind run inside :meth:`deferred`.
    """

    def __init__(self) -> None:
        self.interrupted = False
        self._raised = False
        self._armed = False
        self._process = False
        self._previous_hook: Callable[[sys.UnraisableHookArgs], Any] | None = None

    def _installed(self) -> bool:
        """True when this latch is the SIGINT handler (a method, so that the identity test
        does not narrow ``self`` to the type :func:`signal.getsignal` returns)."""
        return signal.getsignal(signal.SIGINT) is self

    def _unraisable(self, report: sys.UnraisableHookArgs) -> None:
        """``sys.unraisablehook`` while installed: a KeyboardInterrupt of ours is not news."""
        if isinstance(report.exc_value, KeyboardInterrupt) and self.interrupted:
            return
        (self._previous_hook or sys.__unraisablehook__)(report)

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        self.interrupted = True
        if self._armed and not self._raised:
            self._raised = True
            raise KeyboardInterrupt

    def check(self) -> None:
        """Raise KeyboardInterrupt if a Ctrl-C has come (it may have been swallowed)."""
        if self.interrupted:
            raise KeyboardInterrupt

    def install(self, armed: bool = True) -> None:
        """Handle SIGINT here (main thread only; a handler someone else set is kept). Already
        installed, the state (a signal that came while the program was starting) is kept."""
        if self._installed():
            if armed:
                self.arm()
            return
        self.interrupted = False
        self._raised = False
        self._armed = armed
        if threading.current_thread() is threading.main_thread() and (
            signal.getsignal(signal.SIGINT) is signal.default_int_handler
        ):
            signal.signal(signal.SIGINT, self)
            self._previous_hook = sys.unraisablehook
            sys.unraisablehook = self._unraisable

    def arm(self) -> None:
        """Raise from now on; raise at once for a signal that came while unarmed."""
        self._armed = True
        if self.interrupted and not self._raised:
            self._raised = True
            raise KeyboardInterrupt

    @property
    def armed(self) -> bool:
        """True when a SIGINT raises KeyboardInterrupt (else it is only recorded)."""
        return self._armed

    def disarm(self) -> None:
        """Only record from now on."""
        self._armed = False

    def deferred(self) -> _Deferred:
        """A context in which a Ctrl-C is only recorded, and raised when it ends.

        For compiled code that calls back into Python and cannot pass an exception
        through: FCL's broad-phase traversal calls its Python callback from Cython,
        which prints a KeyboardInterrupt raised there as "Exception ignored" and goes
        on; and for the imports of compiled modules whose initialisation runs Python
        code (nanobind's, under trimesh and qpsolvers), where a KeyboardInterrupt aborts
        the process (SIGABRT). Inside ``with latch.deferred():`` the handler raises nothing; on leaving,
        a signal that came meanwhile raises KeyboardInterrupt (once, as :meth:`arm`
        does). Costs two attribute writes when the handler is not installed.
        """
        return _Deferred(self)

    def keep(self) -> None:
        """Never give SIGINT back (the program: a late signal must not raise at exit)."""
        self._process = True

    def uninstall(self) -> None:
        """Give SIGINT back to Python's default handler (not in the program's own process)."""
        if self._process:
            return
        if threading.current_thread() is threading.main_thread() and self._installed():
            signal.signal(signal.SIGINT, signal.default_int_handler)
            if sys.unraisablehook == self._unraisable:
                sys.unraisablehook = self._previous_hook or sys.__unraisablehook__
            self._previous_hook = None


class _Deferred:
    """The context of :meth:`_InterruptLatch.deferred` (re-entrant: an inner one restores
    the outer one's unarmed state and raises nothing; in another thread than the main one
    it changes nothing)."""

    __slots__ = ("_latch", "_was_armed")

    def __init__(self, latch: _InterruptLatch) -> None:
        self._latch = latch
        self._was_armed = False

    def __enter__(self) -> None:
        # Only the main thread: it alone receives signals, and a KeyboardInterrupt raised
        # on leaving must not end another thread instead of the program.
        self._was_armed = self._latch.armed and threading.current_thread() is _MAIN
        if self._was_armed:
            self._latch.disarm()

    def __exit__(self, *exc: object) -> None:
        if self._was_armed:
            self._latch.arm()


_MAIN = threading.main_thread()
latch = _InterruptLatch()
