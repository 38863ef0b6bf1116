"""Warnings logged in worker processes, shown once by the process that started them.

A sweep's runs and a generate block's scenes run in other processes (:mod:`wmm.sweep.pool`,
:func:`wmm.scenes.generate`). What wmm logs there at ``WARNING`` or above, e.g. TIAGo's
antenna inertias (:mod:`wmm.model.urdf_info`, once per process), was printed by each worker
on the terminal it shares, once per worker and into the middle of the caller's progress bar.
Now the task collects it (:func:`captured`), returns it with its result, and the caller
logs it (:func:`replay`) through its own handlers, each message once per process (a second
sweep in the same Python process shows a message it showed before no more, as the URDF's
own warning is once per process).

Records travel as ``(logger name, level, message)`` tuples: plain data that pickles
wherever the result goes (a local worker's pipe, a Dask cluster); a traceback attached to a
record is not kept.

Threads: a Dask worker runs several tasks at once, each in its own thread. A capture
collects the records of its own thread only; while any thread captures, the records of the
others go on to the handlers they would have reached.
"""

from __future__ import annotations

import contextlib
import logging
import threading
from collections.abc import Iterable, Iterator

__all__ = ["Record", "captured", "replay"]

#: ``(logger name, level, message)``.
Record = tuple[str, int, str]

#: The logger whose records (and its children's) a capture collects.
LOGGER = "wmm"

#: The records :func:`replay` has logged in this process.
_SHOWN: set[Record] = set()

_lock = threading.Lock()
_local = threading.local()
#: ``(handler, the logger's propagate before)`` while any thread captures, else None.
_installed: tuple[logging.Handler, bool] | None = None
_active = 0


def _pass_on(record: logging.LogRecord) -> None:
    """What propagation from :data:`LOGGER` would have done with ``record``: its ancestors'
    handlers, or Python's last resort where none has any."""
    logger: logging.Logger | None = logging.getLogger(LOGGER).parent
    found = 0
    while logger is not None:
        for handler in logger.handlers:
            found += 1
            if record.levelno >= handler.level:
                handler.handle(record)
        if not logger.propagate:
            break
        logger = logger.parent
    last = logging.lastResort
    if not found and last is not None and record.levelno >= last.level:
        last.handle(record)


class _Relay(logging.Handler):
    """On :data:`LOGGER` while a capture is active: a capturing thread's ``WARNING`` and
    above into its list, every other record on (:func:`_pass_on`)."""

    def emit(self, record: logging.LogRecord) -> None:
        into = getattr(_local, "into", None)
        if into is not None and record.levelno >= logging.WARNING:
            try:
                into.append((record.name, record.levelno, record.getMessage()))
            except Exception:  # a bad format string: logging's own reporting
                self.handleError(record)
        else:
            _pass_on(record)


def _begin(into: list[Record]) -> list[Record] | None:
    global _active, _installed
    outer = getattr(_local, "into", None)
    _local.into = into
    with _lock:
        if _active == 0:
            logger = logging.getLogger(LOGGER)
            handler = _Relay()
            _installed = (handler, logger.propagate)
            logger.addHandler(handler)
            logger.propagate = False
        _active += 1
    return outer


def _end(outer: list[Record] | None) -> None:
    global _active, _installed
    _local.into = outer
    with _lock:
        _active -= 1
        if _active == 0 and _installed is not None:
            (handler, propagate), _installed = _installed, None
            logger = logging.getLogger(LOGGER)
            logger.removeHandler(handler)
            logger.propagate = propagate


@contextlib.contextmanager
def captured() -> Iterator[list[Record]]:
    """Collect what wmm's loggers log at ``WARNING`` or above in this thread, instead of
    showing it.

    Yields the list the records are appended to. Where the body raises, the records are
    logged here after all (the caller gets no result to show them with) and the exception
    goes on.
    """
    records: list[Record] = []
    outer = _begin(records)
    try:
        yield records
    except BaseException:
        _end(outer)
        for name, level, message in records:
            logging.getLogger(name).log(level, "%s", message)
        raise
    _end(outer)


def replay(records: Iterable[Record] | None) -> int:
    """Log each record here that this process has not logged before; return how many."""
    shown = 0
    for record in records or ():
        name, level, message = record
        key = (str(name), int(level), str(message))
        if key in _SHOWN:
            continue
        _SHOWN.add(key)
        logging.getLogger(key[0]).log(key[1], "%s", key[2])
        shown += 1
    return shown
